//! The processes of one render on several machines (`mpirun -np N sppm render ...`; the `mpi`
//! feature's `crate::cluster::MpiRanks`): what a split render (device_split.rs) needs of them.
//! Every rank runs the same iterations in lock step on its own devices; its place in the
//! split is its rank, the exchange of the pass sums adds over the ranks too, and the lead
//! (rank 0) decides when the render stops, writes the outputs and the checkpoints.

/// Collective operations over the ranks of one render: every rank calls each of them in the
/// same order.
pub trait Ranks {
    /// This process's rank; rank 0 leads.
    fn rank(&self) -> usize;
    /// Processes in the render.
    fn count(&self) -> usize;
    /// Every rank's `values` added element by element (wrapping), on every rank.
    fn sum(&self, values: &mut [u64]);
    /// Every rank's `values` (of one length on all), in rank order, on every rank.
    fn gather(&self, values: &[f64]) -> Vec<f64>;
    /// The lead's `flag`, on every rank.
    fn lead_says(&self, flag: bool) -> bool;
}
