//! How many CPU threads a training run uses, chosen by the model's size.
//!
//! With the `rayon` feature burn flex splits every large enough matrix product across rayon's
//! threads. That pays for the paper's IDM (4.7 M parameters: +20-35 % steps/s on 2 cores) but
//! costs the policy network (37 k parameters) a quarter of its speed, where handing each small
//! product to another thread takes longer than computing it. So a model below
//! [`PARALLEL_FROM_PARAMS`] trains inside a one-thread rayon pool, where those products run
//! inline, and a larger one on rayon's global pool. Without `rayon` everything runs on the calling
//! thread and this is a no-op.
//!
//! Measured with `cargo bench -p fabco-learning --bench idm_train_step` (rayon is a default feature)
//! (`FABCO_BENCH_POOL=1` runs a model in the one-thread pool; see the manual's speed table).

/// Models with at least this many parameters train on all threads (with `rayon`).
pub const PARALLEL_FROM_PARAMS: usize = 1_000_000;

/// Where a training run's tensor work runs.
#[derive(Debug)]
pub(crate) struct TrainThreads {
    #[cfg(feature = "rayon")]
    pool: Option<rayon::ThreadPool>,
}

impl TrainThreads {
    /// The threads for a model of `num_params` parameters.
    pub(crate) fn for_model(num_params: usize) -> Self {
        #[cfg(feature = "rayon")]
        {
            let pool = (num_params < PARALLEL_FROM_PARAMS)
                .then(|| {
                    rayon::ThreadPoolBuilder::new()
                        .num_threads(1)
                        .thread_name(|_| "fabco-train-1".into())
                        .build()
                        .map_err(|e| log::warn!("no one-thread pool ({e}); training on rayon's global pool"))
                        .ok()
                })
                .flatten();
            Self { pool }
        }
        #[cfg(not(feature = "rayon"))]
        {
            let _ = num_params;
            Self {}
        }
    }

    /// The number of threads the work of [`Self::run`] is split across.
    pub(crate) fn threads(&self) -> usize {
        #[cfg(feature = "rayon")]
        {
            self.pool
                .as_ref()
                .map_or_else(rayon::current_num_threads, rayon::ThreadPool::current_num_threads)
        }
        #[cfg(not(feature = "rayon"))]
        {
            1
        }
    }

    /// Runs `work` on these threads and returns its result.
    pub(crate) fn run<R: Send>(&self, work: impl FnOnce() -> R + Send) -> R {
        #[cfg(feature = "rayon")]
        if let Some(pool) = &self.pool {
            return pool.install(work);
        }
        work()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_models_run_on_one_thread_and_large_ones_on_all() {
        let small = TrainThreads::for_model(PARALLEL_FROM_PARAMS - 1);
        assert_eq!(small.threads(), 1);
        assert_eq!(small.run(|| 2 + 2), 4);
        let large = TrainThreads::for_model(PARALLEL_FROM_PARAMS);
        let all = if cfg!(feature = "rayon") {
            std::thread::available_parallelism().map_or(1, usize::from)
        } else {
            1
        };
        assert_eq!(large.threads(), all);
    }
}
