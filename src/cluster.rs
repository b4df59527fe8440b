//! One render across MPI ranks (the `mpi` feature): `mpirun -np N sppm render ...` or `srun`
//! runs one process per device, joined here into [`Ranks`] for the split render
//! (src/render/device_split.rs). The pass sums are added by `MPI_Allreduce` with `MPI_SUM` on
//! 64-bit unsigned integers, which wraps as the host's adds do, so the bits are those of one
//! process with the same devices.

use mpi::collective::SystemOperation;
use mpi::environment::Universe;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

use crate::render::Ranks;

/// Variables a launcher (OpenMPI's mpirun, PMI or PMIx under Slurm's srun) sets in each rank.
const LAUNCHER_VARIABLES: [&str; 3] = ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"];

/// Each rank's index among the ranks on its machine, as the launchers name it.
const LOCAL_RANK_VARIABLES: [&str; 4] = [
    "OMPI_COMM_WORLD_LOCAL_RANK",
    "SLURM_LOCALID",
    "MPI_LOCALRANKID",
    "PMI_LOCAL_RANK",
];

/// The ranks of this render; MPI is finalized when it is dropped.
pub struct MpiRanks {
    world: SimpleCommunicator,
    _universe: Universe,
}

impl MpiRanks {
    /// The ranks, when a launcher started this process among two or more; None otherwise (a
    /// render in one process).
    pub fn join() -> Result<Option<MpiRanks>, String> {
        if !LAUNCHER_VARIABLES
            .iter()
            .any(|v| std::env::var_os(v).is_some())
        {
            return Ok(None);
        }
        let universe = mpi::initialize().ok_or("MPI is already initialized")?;
        let world = universe.world();
        if world.size() < 2 {
            return Ok(None);
        }
        Ok(Some(MpiRanks {
            world,
            _universe: universe,
        }))
    }

    /// This rank's index among those on its machine (0 when the launcher does not say): it picks
    /// this rank's entry of a `--device` list.
    pub fn local_rank() -> usize {
        LOCAL_RANK_VARIABLES
            .iter()
            .find_map(|v| std::env::var(v).ok()?.parse().ok())
            .unwrap_or(0)
    }
}

impl Ranks for MpiRanks {
    fn rank(&self) -> usize {
        self.world.rank() as usize
    }

    fn count(&self) -> usize {
        self.world.size() as usize
    }

    fn sum(&self, values: &mut [u64]) {
        let mine = values.to_vec();
        self.world
            .all_reduce_into(&mine[..], values, SystemOperation::sum());
    }

    fn gather(&self, values: &[f64]) -> Vec<f64> {
        let mut all = vec![0.0; values.len() * self.count()];
        self.world.all_gather_into(values, &mut all[..]);
        all
    }

    fn lead_says(&self, flag: bool) -> bool {
        let mut value = flag as u8;
        self.world.process_at_rank(0).broadcast_into(&mut value);
        value != 0
    }
}
