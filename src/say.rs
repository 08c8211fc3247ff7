//! Standard output of the binary. A reader that has gone (`| head`) ends the printing
//! quietly, as Unix tools do, and the command keeps its own exit code (its results are
//! written and judged either way); any other write error (a full device) is an error
//! naming standard output. Diagnostics go to stderr through [`hydem::note!`], which
//! never fails.

use std::sync::atomic::{AtomicBool, Ordering};

/// The reader of stdout has gone: print nothing more.
static GONE: AtomicBool = AtomicBool::new(false);

/// Write `args` to stdout and flush.
pub(crate) fn emit(args: std::fmt::Arguments) -> anyhow::Result<()> {
    use std::io::Write;
    if GONE.load(Ordering::Relaxed) {
        return Ok(());
    }
    let mut out = std::io::stdout().lock();
    match out.write_fmt(args).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
            GONE.store(true, Ordering::Relaxed);
            Ok(())
        }
        Err(e) => Err(anyhow::anyhow!("cannot write to standard output: {e}")),
    }
}

/// `println!` through [`emit`]; `?` on its error.
macro_rules! say {
    ($($t:tt)*) => {
        $crate::say::emit(format_args!("{}\n", format_args!($($t)*)))?
    };
}

/// `print!` through [`emit`].
macro_rules! say_part {
    ($($t:tt)*) => {
        $crate::say::emit(format_args!($($t)*))?
    };
}
