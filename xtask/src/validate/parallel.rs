//! Independent runs (one scenario seed each) on every core, their results in the order of the
//! runs: the same report whatever the number of cores.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use anyhow::Result;

/// `run(k)` for `k` in `0..n`, on as many threads as the machine has cores (at most `n`), each
/// thread taking the next run as it finishes one; the results in the order of `k`, or the
/// first run's error (by `k`).
pub fn runs<T: Send>(n: usize, run: impl Fn(usize) -> Result<T> + Sync) -> Result<Vec<T>> {
    let threads = std::thread::available_parallelism().map_or(1, |c| c.get()).min(n).max(1);
    let next = AtomicUsize::new(0);
    let slots: Mutex<Vec<Option<Result<T>>>> = Mutex::new((0..n).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    if k >= n {
                        break;
                    }
                    let result = run(k);
                    if let Ok(mut slots) = slots.lock() {
                        slots[k] = Some(result);
                    }
                }
            });
        }
    });
    let slots = slots.into_inner().map_err(|_| anyhow::anyhow!("a run panicked"))?;
    slots.into_iter().map(|s| s.unwrap_or_else(|| Err(anyhow::anyhow!("a run did not finish")))).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_come_back_in_order_with_the_first_error() {
        let out = runs(37, |k| Ok(k * k)).expect("no error");
        assert_eq!(out, (0..37).map(|k| k * k).collect::<Vec<_>>());
        let err = runs(20, |k| if k == 7 || k == 13 { Err(anyhow::anyhow!("run {k}")) } else { Ok(k) });
        assert_eq!(err.expect_err("fails").to_string(), "run 7");
        assert!(runs(0, Ok::<usize, anyhow::Error>).expect("empty").is_empty());
    }
}
