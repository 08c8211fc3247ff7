//! A team of threads that stays awake between the parallel regions of a time step.
//!
//! A step has two parallel regions (the pair and wall forces, then the gather with the
//! integration), each of some 50-300 µs on a few thousand grains. A thread pool that
//! lets its threads sleep between them pays a wake-up at every region, and a task that
//! starts late cannot be helped (README, "Performance"). The team's threads wait for
//! up to [`SPIN`] after each region (spinning, then yielding their core between checks
//! after [`PURE_SPIN`]), so the next region finds them awake, and park after that (so a
//! run that writes its output, or waits, does not keep a core busy).
//!
//! [`Team::run`] calls `job(t)` on the caller (`t = 0`) and on every member `t` that
//! arrives while the job is open, and returns when all that joined have finished. A
//! member that arrives after the caller has finished its own part stays out (on a
//! machine with more threads than cores, a member that is not scheduled does not hold
//! the step up). So a job must not count on any member but the caller: it hands out
//! its work to whoever claims it. What a member works on is the job's business: the engine's jobs claim fixed chunks of slots or particles one at a time
//! ([`Parts`]), and every chunk computes what it did before, in the same order, into
//! its own slots and its own partial sum (summed in chunk order afterwards), so the
//! results are bitwise the same for any team size and any claiming order.
//!
//! The one piece of `unsafe` in the crate is here: the job is a reference that lives on
//! the caller's stack, and the members are threads that outlive the call. `run` hands
//! them the reference with its lifetime erased, closes the job when its own part is
//! done, and does not return (nor unwind) before every member that joined has left.

use std::cell::UnsafeCell;
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long a member waits for the next job before it parks.
pub const SPIN: Duration = Duration::from_micros(500);

/// How long a waiting thread spins before it yields its core between checks (so that
/// on a machine with more threads than cores, the thread it waits for gets to run).
pub const PURE_SPIN: Duration = Duration::from_micros(50);

/// One round of waiting that started at `t0`: a spin, or a yield after [`PURE_SPIN`].
/// Returns how long the wait has lasted, checked every 256 rounds (else zero).
#[inline]
fn wait_round(t0: Instant, rounds: &mut u32) -> Duration {
    *rounds = rounds.wrapping_add(1);
    if !(*rounds).is_multiple_of(256) {
        std::hint::spin_loop();
        return Duration::ZERO;
    }
    let waited = t0.elapsed();
    if waited > PURE_SPIN {
        std::thread::yield_now();
    }
    waited
}

type Job = dyn Fn(usize) + Sync;

struct Shared {
    /// Incremented by the leader for every job (and to stop).
    epoch: AtomicU64,
    /// The epoch of the job members may join (0: none).
    open: AtomicU64,
    /// Members between their check of `open` and the end of their part (or of the
    /// check, when they stay out).
    active: AtomicUsize,
    /// A member's job panicked.
    panicked: AtomicBool,
    stop: AtomicBool,
    /// Members parked on `wake`.
    sleepers: AtomicUsize,
    lock: Mutex<()>,
    wake: Condvar,
    /// The current job: written by the leader only while no member can read it (no job
    /// open, and no member joined), read by members that joined it.
    job: UnsafeCell<Option<*const Job>>,
}

// SAFETY: `job` is the only field that is not Sync by itself. It is written only by the
// leader between jobs, when no job is open and no member has joined one (members read
// it only after joining an open job, and the leader closes the job and waits for every
// member that joined before it returns), and the pointer it holds is to a `Sync`
// closure.
unsafe impl Sync for Shared {}
// SAFETY: as above; the pointer is only dereferenced under that protocol.
unsafe impl Send for Shared {}

/// A team of `size` threads (the caller and `size - 1` members it starts).
pub struct Team {
    size: usize,
    shared: Arc<Shared>,
    members: Vec<JoinHandle<()>>,
}

impl std::fmt::Debug for Team {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Team({})", self.size)
    }
}

impl Team {
    /// A team of `size` (at least 1; 1 starts no thread and runs every job inline).
    pub fn new(size: usize) -> Team {
        let size = size.max(1);
        let shared = Arc::new(Shared {
            epoch: AtomicU64::new(0),
            open: AtomicU64::new(0),
            active: AtomicUsize::new(0),
            panicked: AtomicBool::new(false),
            stop: AtomicBool::new(false),
            sleepers: AtomicUsize::new(0),
            lock: Mutex::new(()),
            wake: Condvar::new(),
            job: UnsafeCell::new(None),
        });
        let members = (1..size)
            .map(|t| {
                let s = Arc::clone(&shared);
                std::thread::Builder::new()
                    .name(format!("hydem-team-{t}"))
                    .spawn(move || member(&s, t))
                    .expect("the operating system refused a thread for the solver's team")
            })
            .collect();
        Team { size, shared, members }
    }

    /// Threads in the team, the caller included.
    pub fn size(&self) -> usize {
        self.size
    }

    /// Call `job(0)` here and `job(t)` on each member `t` that joins before `job(0)`
    /// returns; wait for those. A panic in any of them is passed on after all are done.
    pub fn run(&mut self, job: &(dyn Fn(usize) + Sync)) {
        if self.size == 1 {
            job(0);
            return;
        }
        let s = &*self.shared;
        // SAFETY: the lifetime is erased so that the members may hold the reference;
        // a member uses it only after joining this job (below: `open` is this epoch),
        // and this function closes the job and waits for every member that joined
        // before it returns or unwinds (`catch_unwind` around the leader's part).
        let erased: &'static Job = unsafe { std::mem::transmute::<&(dyn Fn(usize) + Sync), &'static Job>(job) };
        // SAFETY: no job is open and no member has joined one (the last `run` waited
        // for `active` to reach 0 after closing), so no member reads `job` now.
        unsafe { *s.job.get() = Some(erased as *const Job) };
        let epoch = s.epoch.load(Ordering::Relaxed) + 1;
        s.open.store(epoch, Ordering::SeqCst);
        s.epoch.store(epoch, Ordering::SeqCst);
        if s.sleepers.load(Ordering::SeqCst) > 0 {
            let _g = s.lock.lock().unwrap_or_else(|e| e.into_inner());
            s.wake.notify_all();
        }
        let mine = catch_unwind(AssertUnwindSafe(|| job(0)));
        // Close: a member that checks `open` from now on stays out; one that checked
        // before is counted in `active` (it counts itself before it checks).
        s.open.store(0, Ordering::SeqCst);
        let t0 = Instant::now();
        let mut rounds = 0u32;
        while s.active.load(Ordering::SeqCst) > 0 {
            wait_round(t0, &mut rounds);
        }
        if let Err(p) = mine {
            resume_unwind(p);
        }
        if s.panicked.swap(false, Ordering::Relaxed) {
            panic!("a thread of the solver's team panicked (its message is above)");
        }
    }
}

impl Drop for Team {
    fn drop(&mut self) {
        let s = &*self.shared;
        s.stop.store(true, Ordering::SeqCst);
        s.epoch.fetch_add(1, Ordering::SeqCst);
        {
            let _g = s.lock.lock().unwrap_or_else(|e| e.into_inner());
            s.wake.notify_all();
        }
        for m in self.members.drain(..) {
            let _ = m.join();
        }
    }
}

/// A member's life: wait for a new epoch (spinning, then parked), join its job if it is
/// still open, leave.
fn member(s: &Shared, t: usize) {
    let mut seen = 0u64;
    loop {
        let t0 = Instant::now();
        let mut rounds = 0u32;
        loop {
            let e = s.epoch.load(Ordering::Acquire);
            if e != seen {
                seen = e;
                break;
            }
            if wait_round(t0, &mut rounds) > SPIN {
                let mut g = s.lock.lock().unwrap_or_else(|e| e.into_inner());
                s.sleepers.fetch_add(1, Ordering::SeqCst);
                while s.epoch.load(Ordering::SeqCst) == seen {
                    g = s.wake.wait(g).unwrap_or_else(|e| e.into_inner());
                }
                s.sleepers.fetch_sub(1, Ordering::SeqCst);
            }
        }
        if s.stop.load(Ordering::Acquire) {
            return;
        }
        s.active.fetch_add(1, Ordering::SeqCst);
        if s.open.load(Ordering::SeqCst) == seen {
            // SAFETY: this member joined the open job of the epoch it saw: the leader
            // wrote the job before opening it and keeps it alive until `active` is 0.
            let job = unsafe { (*s.job.get()).map(|p| &*p) };
            if let Some(job) = job {
                if catch_unwind(AssertUnwindSafe(|| job(t))).is_err() {
                    s.panicked.store(true, Ordering::Relaxed);
                }
            }
        }
        s.active.fetch_sub(1, Ordering::SeqCst);
    }
}

/// Items for the members of a team to claim, each once. Member 1 claims from the back,
/// every other member from the front: with two members each works through its own end
/// of the items (the same items step after step, which keeps them in its cache) until
/// the two meet, so the shares balance themselves. Which member computes an item does
/// not change what the item computes.
pub struct Parts<T> {
    items: Vec<Mutex<Option<T>>>,
    taken: AtomicUsize,
    front: AtomicUsize,
    back: AtomicUsize,
}

impl<T> Parts<T> {
    /// The items.
    pub fn new(items: impl IntoIterator<Item = T>) -> Parts<T> {
        Parts {
            items: items.into_iter().map(|p| Mutex::new(Some(p))).collect(),
            taken: AtomicUsize::new(0),
            front: AtomicUsize::new(0),
            back: AtomicUsize::new(0),
        }
    }

    /// The next unclaimed item for member `t` (`None` when all are claimed). Every
    /// successful claim is one of the `n` items: front claims get `0, 1, ...`, back
    /// claims `n - 1, n - 2, ...`, and there are `n` successful claims in all, so the
    /// two runs never overlap.
    pub fn claim(&self, t: usize) -> Option<T> {
        let n = self.items.len();
        if self.taken.fetch_add(1, Ordering::Relaxed) >= n {
            return None;
        }
        let k = if t == 1 {
            n - 1 - self.back.fetch_add(1, Ordering::Relaxed)
        } else {
            self.front.fetch_add(1, Ordering::Relaxed)
        };
        self.items[k].lock().unwrap_or_else(|e| e.into_inner()).take()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_item_is_claimed_once_over_many_jobs_and_parked_members_wake() {
        for size in [1, 2, 3, 5] {
            let mut team = Team::new(size);
            let mut data = vec![0u64; 1003];
            for round in 0..200u64 {
                let parts = Parts::new(data.chunks_mut(7));
                team.run(&|t| {
                    while let Some(p) = parts.claim(t) {
                        for x in p.iter_mut() {
                            *x += round + 1;
                        }
                    }
                });
                if round % 50 == 0 {
                    // Let the members park, then wake them with the next job.
                    std::thread::sleep(SPIN * 3);
                }
            }
            let want: u64 = (1..=200).sum();
            assert!(data.iter().all(|&x| x == want), "size {size}");
        }
    }

    #[test]
    fn the_caller_runs_every_job_and_members_join_when_awake() {
        let mut team = Team::new(3);
        let hits: Vec<AtomicUsize> = (0..3).map(|_| AtomicUsize::new(0)).collect();
        for _ in 0..100 {
            team.run(&|t| {
                hits[t].fetch_add(1, Ordering::Relaxed);
                // Long enough for awake members to join.
                std::thread::sleep(Duration::from_millis(1));
            });
        }
        assert_eq!(hits[0].load(Ordering::Relaxed), 100);
        // Members join most jobs (they are spinning), never more than once each.
        for h in &hits[1..] {
            let n = h.load(Ordering::Relaxed);
            assert!((1..=100).contains(&n), "a member joined {n} of 100 jobs");
        }
    }

    #[test]
    fn a_panicking_member_is_reported_to_the_caller() {
        let mut team = Team::new(2);
        // The caller waits long enough for member 1 to join and panic.
        let r = catch_unwind(AssertUnwindSafe(|| {
            team.run(&|t| {
                if t == 1 {
                    panic!("member 1 fails on purpose");
                }
                std::thread::sleep(Duration::from_millis(200));
            })
        }));
        assert!(r.is_err(), "member 1's panic was lost");
        // The team still works afterwards.
        let hits = AtomicUsize::new(0);
        team.run(&|_| {
            hits.fetch_add(1, Ordering::Relaxed);
        });
        assert!(hits.load(Ordering::Relaxed) >= 1);
    }
}
