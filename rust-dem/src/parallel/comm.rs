//! Transport between the ranks of a decomposed run: MPI through the `mpi`
//! crate (rsmpi, bound with bindgen to the system's Open MPI, the MPI that
//! Debian's OpenFOAM uses). Everything travels as `f64` words; integers
//! (ids, cells) travel as their bit patterns ([`word`], [`bits`]), which MPI
//! copies unchanged.

use crate::error::{DemError, Result};

/// A u64 carried in an f64 word, bit for bit.
#[inline]
pub fn word(x: u64) -> f64 {
    f64::from_bits(x)
}

/// The u64 an f64 word carries ([`word`]).
#[inline]
pub fn bits(x: f64) -> u64 {
    x.to_bits()
}

/// The ranks of one decomposed run.
pub struct Comm {
    #[cfg(feature = "mpi")]
    world: mpi::topology::SimpleCommunicator,
    rank: usize,
    size: usize,
}

// The communicator is used by one thread at a time (the world's step runs
// on one thread of its pool, the runner's loop on the main thread), which
// is what MPI_THREAD_SERIALIZED, the level the runner asks for, allows.
unsafe impl Send for Comm {}

impl std::fmt::Debug for Comm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Comm {{ rank: {}, size: {} }}", self.rank, self.size)
    }
}

#[cfg(feature = "mpi")]
mod imp {
    use super::*;
    use mpi::collective::SystemOperation;
    use mpi::datatype::{Partition, PartitionMut};
    use mpi::traits::*;

    /// MPI started by the runner; dropping it finalises MPI.
    pub struct Universe(mpi::environment::Universe);

    impl Universe {
        /// Start MPI (the runner, under mpirun); None when it was started
        /// already.
        pub fn start() -> Result<Universe> {
            match mpi::initialize_with_threading(mpi::Threading::Serialized) {
                Some((u, t)) if t >= mpi::Threading::Serialized => Ok(Universe(u)),
                Some((_, t)) => Err(DemError::Input(format!(
                    "this MPI gives thread level {t:?}; the DEM needs MPI_THREAD_SERIALIZED (Open MPI 4 gives it)"
                ))),
                None => Err(DemError::State("MPI was started already".into())),
            }
        }

        /// The ranks of MPI_COMM_WORLD.
        pub fn world(&self) -> Comm {
            let world = self.0.world();
            let (rank, size) = (world.rank() as usize, world.size() as usize);
            Comm { world, rank, size }
        }
    }

    impl Comm {
        /// The ranks of MPI_COMM_WORLD of an MPI the host started (the
        /// solver's: OpenFOAM's Pstream, on MPI_COMM_WORLD).
        pub fn host_world() -> Result<Comm> {
            if !mpi::environment::is_initialized() {
                return Err(DemError::State("a decomposed DEM needs MPI, which the host has not started".into()));
            }
            let world = mpi::topology::SimpleCommunicator::world();
            let (rank, size) = (world.rank() as usize, world.size() as usize);
            Ok(Comm { world, rank, size })
        }

        /// Send `send[r]` to rank r, for every r (empty ones too); returns
        /// what each rank sent here, by rank.
        pub fn exchange(&self, send: &[Vec<f64>]) -> Result<Vec<Vec<f64>>> {
            if send.len() != self.size {
                return Err(DemError::State(format!("exchange with {} buffers on {} ranks", send.len(), self.size)));
            }
            let count = |n: usize| {
                i32::try_from(n).map_err(|_| DemError::State(format!("a message of {n} words is beyond MPI's int counts")))
            };
            let sc: Vec<i32> = send.iter().map(|s| count(s.len())).collect::<Result<_>>()?;
            let mut rc = vec![0i32; self.size];
            self.world.all_to_all_into(&sc[..], &mut rc[..]);
            let displ = |c: &[i32]| -> Result<Vec<i32>> {
                let mut d = Vec::with_capacity(c.len());
                let mut a = 0usize;
                for &x in c {
                    d.push(count(a)?);
                    a += x as usize;
                }
                Ok(d)
            };
            let (sd, rd) = (displ(&sc)?, displ(&rc)?);
            let flat: Vec<f64> = send.concat();
            let mut recv = vec![0.0f64; rc.iter().map(|&c| c as usize).sum()];
            {
                let sp = Partition::new(&flat[..], &sc[..], &sd[..]);
                let mut rp = PartitionMut::new(&mut recv[..], &rc[..], &rd[..]);
                self.world.all_to_all_varcount_into(&sp, &mut rp);
            }
            let mut out = Vec::with_capacity(self.size);
            for r in 0..self.size {
                let a = rd[r] as usize;
                out.push(recv[a..a + rc[r] as usize].to_vec());
            }
            Ok(out)
        }

        /// Element-wise sum over the ranks, in place.
        pub fn sum(&self, v: &mut [f64]) {
            let local = v.to_vec();
            self.world.all_reduce_into(&local[..], v, SystemOperation::sum());
        }

        /// Element-wise maximum over the ranks, in place.
        pub fn max(&self, v: &mut [f64]) {
            let local = v.to_vec();
            self.world.all_reduce_into(&local[..], v, SystemOperation::max());
        }

        /// End every rank of the run with `code` (after an error on one
        /// rank: the others would wait for it forever).
        pub fn abort(&self, code: i32) -> ! {
            self.world.abort(code)
        }
    }
}

#[cfg(feature = "mpi")]
pub use imp::Universe;

impl Comm {
    /// This rank.
    pub fn rank(&self) -> usize {
        self.rank
    }

    /// Number of ranks.
    pub fn size(&self) -> usize {
        self.size
    }

    /// True on the rank that writes (rank 0).
    pub fn is_master(&self) -> bool {
        self.rank == 0
    }

    /// True when `b` holds on every rank.
    pub fn all(&self, b: bool) -> bool {
        !self.any(!b)
    }

    /// True when `b` holds on any rank.
    pub fn any(&self, b: bool) -> bool {
        let mut v = [b as u8 as f64];
        self.max(&mut v);
        v[0] > 0.0
    }
}

#[cfg(not(feature = "mpi"))]
impl Comm {
    /// Built without MPI: refused.
    pub fn host_world() -> Result<Comm> {
        Err(DemError::Input("this rust-dem was built without MPI (cargo's --no-default-features): a decomposed DEM needs the default features".into()))
    }
    /// Built without MPI: there is one rank.
    pub fn exchange(&self, send: &[Vec<f64>]) -> Result<Vec<Vec<f64>>> {
        Ok(send.to_vec())
    }
    /// Built without MPI: nothing to sum.
    pub fn sum(&self, _v: &mut [f64]) {}
    /// Built without MPI: nothing to reduce.
    pub fn max(&self, _v: &mut [f64]) {}
    /// Built without MPI: exits.
    pub fn abort(&self, code: i32) -> ! {
        std::process::exit(code)
    }
}
