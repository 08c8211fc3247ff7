//! Per-contact parameters kept once per distinct value.
//!
//! The linear law without dashpots gives every pair of the same two materials the
//! same parameters (40 bytes), so a list of 100,000 pairs holds a handful of distinct
//! values. The kernels read them as `table[idx[k]]`: 4 bytes per slot in the stream
//! instead of the whole parameter set, and the table stays in L1. Laws whose
//! parameters differ per pair (Hertz: the effective radius) keep one entry per slot.
//! The values are those the law computed, so the forces are the same to the bit.

/// Slot `k`'s parameters are `table[idx[k]]`.
#[derive(Clone, Debug)]
pub(super) struct ParamTable<P> {
    table: Vec<P>,
    idx: Vec<u32>,
}

impl<P> Default for ParamTable<P> {
    fn default() -> Self {
        ParamTable {
            table: Vec::new(),
            idx: Vec::new(),
        }
    }
}

/// Above this many distinct values the table gives up and keeps one per slot.
const DISTINCT: usize = 64;

impl<P: Copy + PartialEq> ParamTable<P> {
    /// The table of the slots' parameters `slots` (one per slot, in slot order).
    pub(super) fn from_slots(slots: Vec<P>) -> Self
    where
        P: Send + Sync,
    {
        ParamTable::build(slots.len(), |k| slots[k])
    }

    /// The table of `n` slots whose parameters are `param(k)`, without a list of
    /// one per slot unless the values are too many to share (then computed in
    /// parallel).
    pub(super) fn build(n: usize, param: impl Fn(usize) -> P + Sync) -> Self
    where
        P: Send,
    {
        let mut table: Vec<P> = Vec::new();
        let mut idx = Vec::with_capacity(n);
        let mut last = 0usize;
        for k in 0..n {
            let p = param(k);
            if table.get(last) != Some(&p) {
                match table.iter().position(|q| *q == p) {
                    Some(e) => last = e,
                    None if table.len() < DISTINCT => {
                        last = table.len();
                        table.push(p);
                    }
                    None => {
                        use rayon::prelude::*;
                        let slots = (0..n).into_par_iter().map(&param).collect();
                        return ParamTable::one_per_slot(slots);
                    }
                }
            }
            idx.push(last as u32);
        }
        ParamTable { table, idx }
    }

    fn one_per_slot(slots: Vec<P>) -> Self {
        let idx = (0..slots.len() as u32).collect();
        ParamTable { table: slots, idx }
    }

    /// One entry per slot, in slot order (what a saved state holds).
    pub(super) fn to_slots(&self) -> Vec<P> {
        self.idx.iter().map(|&k| self.table[k as usize]).collect()
    }

    /// The parameters of slot `k`.
    #[inline]
    pub(super) fn get(&self, k: usize) -> &P {
        &self.table[self.idx[k] as usize]
    }

    /// The distinct values.
    pub(super) fn table(&self) -> &[P] {
        &self.table
    }

    /// Each slot's entry in [`ParamTable::table`].
    pub(super) fn idx(&self) -> &[u32] {
        &self.idx
    }

    /// Heap bytes held.
    pub(super) fn bytes(&self) -> usize {
        self.table.capacity() * std::mem::size_of::<P>() + self.idx.capacity() * 4
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_values_share_an_entry_and_many_distinct_ones_keep_a_slot_each() {
        let t = ParamTable::from_slots(vec![1.5, 1.5, 2.0, 1.5, 2.0, 3.0]);
        assert_eq!(t.table(), &[1.5, 2.0, 3.0]);
        assert_eq!(t.idx(), &[0, 0, 1, 0, 1, 2]);
        assert_eq!(t.to_slots(), vec![1.5, 1.5, 2.0, 1.5, 2.0, 3.0]);
        let many: Vec<f64> = (0..1000).map(|k| (k % 100) as f64).collect();
        let t = ParamTable::from_slots(many.clone());
        assert_eq!(
            t.table().len(),
            1000,
            "more than {DISTINCT} distinct values: one per slot"
        );
        assert_eq!(t.to_slots(), many);
        assert_eq!(*t.get(417), 17.0);
    }
}
