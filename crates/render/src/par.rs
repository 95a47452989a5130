//! Data parallelism for the GPU renderer's CPU steps: rayon's pool with the `parallel` feature,
//! else the standard library's scoped threads (no thread-pool dependency, for a program that wants
//! the renderer alone; each call then starts its threads, about 0.1 ms on this 2-core machine, and
//! fresh threads allocate more slowly: cylinder-eraser's tessellation at 512 x 512 took 1.3 to 1.6
//! times as long as with rayon here).
//!
//! The results come back in the input's order. [`flat_map_chunks`]'s chunk boundaries depend only
//! on the input's length and the chunk size, never on the thread count, so a step whose chunks
//! carry state (a solve warm-started from the chunk's last answer) gives the same bits on every
//! machine, with or without the feature; the other helpers call a stateless function per item.

#[cfg(feature = "parallel")]
pub(crate) use with_rayon::*;
#[cfg(not(feature = "parallel"))]
pub(crate) use with_std::*;

#[cfg(feature = "parallel")]
mod with_rayon {
    use rayon::prelude::*;

    /// `f(i)` for every `i` in `0..n`, in parallel, in order.
    pub(crate) fn map_range<R: Send>(n: usize, f: impl Fn(usize) -> R + Sync + Send) -> Vec<R> {
        (0..n).into_par_iter().map(f).collect()
    }

    /// `f(x)` for every item of `items`, in parallel, in order.
    pub(crate) fn map<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync + Send) -> Vec<R> {
        items.par_iter().map(f).collect()
    }

    /// `f(k, chunk)` for each `size`-item chunk of `items` (the last may be shorter), in parallel,
    /// the chunks' results concatenated in order.
    pub(crate) fn flat_map_chunks<T: Sync, R: Send>(
        items: &[T],
        size: usize,
        f: impl Fn(usize, &[T]) -> Vec<R> + Sync + Send,
    ) -> Vec<R> {
        items
            .par_chunks(size.max(1))
            .enumerate()
            .flat_map_iter(|(k, c)| f(k, c))
            .collect()
    }

    /// `f(x)` on every item of `items` in place, in parallel.
    pub(crate) fn for_each_mut<T: Send>(items: &mut [T], f: impl Fn(&mut T) + Sync + Send) {
        items.par_iter_mut().for_each(f)
    }
}

#[cfg(not(feature = "parallel"))]
mod with_std {
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// The number of threads to use: the machine's parallelism, at least 1.
    fn threads() -> usize {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    }

    /// Fewer items than this run on the calling thread: starting threads costs more than they save.
    const MIN_ITEMS: usize = 256;

    /// `f(k)` for every chunk index `k` in `0..chunks`, in parallel (when there are `items` of at
    /// least [`MIN_ITEMS`]), the results in index order.
    fn run_chunks<R: Send>(items: usize, chunks: usize, f: impl Fn(usize) -> R + Sync + Send) -> Vec<R> {
        let workers = threads().min(chunks);
        if workers <= 1 || items < MIN_ITEMS {
            return (0..chunks).map(f).collect();
        }
        let next = AtomicUsize::new(0);
        let mut parts: Vec<(usize, R)> = std::thread::scope(|s| {
            let handles: Vec<_> = (0..workers)
                .map(|_| {
                    s.spawn(|| {
                        let mut done = Vec::new();
                        loop {
                            let k = next.fetch_add(1, Ordering::Relaxed);
                            if k >= chunks {
                                break done;
                            }
                            done.push((k, f(k)));
                        }
                    })
                })
                .collect();
            handles
                .into_iter()
                .flat_map(|h| match h.join() {
                    Ok(done) => done,
                    // A panic in `f` is the caller's bug: carry it on in the calling thread.
                    Err(payload) => std::panic::resume_unwind(payload),
                })
                .collect()
        });
        parts.sort_unstable_by_key(|p| p.0);
        parts.into_iter().map(|p| p.1).collect()
    }

    /// A chunk size that gives every thread several chunks (for uneven work) but not tiny ones.
    fn grain(n: usize) -> usize {
        (n / (threads() * 16)).max(16)
    }

    /// `f(i)` for every `i` in `0..n`, in parallel, in order.
    pub(crate) fn map_range<R: Send>(n: usize, f: impl Fn(usize) -> R + Sync + Send) -> Vec<R> {
        let g = grain(n);
        run_chunks(n, n.div_ceil(g), |k| {
            (k * g..((k + 1) * g).min(n)).map(&f).collect::<Vec<R>>()
        })
        .into_iter()
        .flatten()
        .collect()
    }

    /// `f(x)` for every item of `items`, in parallel, in order.
    pub(crate) fn map<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync + Send) -> Vec<R> {
        map_range(items.len(), |i| f(&items[i]))
    }

    /// `f(k, chunk)` for each `size`-item chunk of `items` (the last may be shorter), in parallel,
    /// the chunks' results concatenated in order.
    pub(crate) fn flat_map_chunks<T: Sync, R: Send>(
        items: &[T],
        size: usize,
        f: impl Fn(usize, &[T]) -> Vec<R> + Sync + Send,
    ) -> Vec<R> {
        let size = size.max(1);
        run_chunks(items.len(), items.len().div_ceil(size), |k| {
            f(k, &items[k * size..((k + 1) * size).min(items.len())])
        })
        .into_iter()
        .flatten()
        .collect()
    }

    /// `f(x)` on every item of `items` in place, in parallel.
    pub(crate) fn for_each_mut<T: Send>(items: &mut [T], f: impl Fn(&mut T) + Sync + Send) {
        let (n, g) = (items.len(), grain(items.len()));
        let mut chunks: Vec<&mut [T]> = items.chunks_mut(g).collect();
        let workers = threads().min(chunks.len());
        if workers <= 1 || n < MIN_ITEMS {
            chunks.iter_mut().for_each(|c| c.iter_mut().for_each(&f));
            return;
        }
        // Each thread takes a run of consecutive chunks: the work per item is even here.
        let per = chunks.len().div_ceil(workers);
        std::thread::scope(|s| {
            for group in chunks.chunks_mut(per) {
                let f = &f;
                s.spawn(move || group.iter_mut().for_each(|c| c.iter_mut().for_each(f)));
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_come_back_in_order_whatever_the_work() {
        // Uneven work: later items finish first on most schedules.
        let got = map_range(1000, |i| {
            let mut x = 0u64;
            for k in 0..(1000 - i) * 50 {
                x = x.wrapping_add(k as u64);
            }
            (i, x)
        });
        assert!(got.iter().enumerate().all(|(i, r)| r.0 == i));
        let squares = map(&[1, 2, 3, 4, 5][..], |x| x * x);
        assert_eq!(squares, vec![1, 4, 9, 16, 25]);
        let v: Vec<u32> = (0..1001).collect();
        let chunked = flat_map_chunks(&v, 64, |k, c| c.iter().map(|x| (k, *x)).collect());
        assert_eq!(chunked.len(), 1001);
        assert!(
            chunked
                .iter()
                .enumerate()
                .all(|(i, (k, x))| *x == i as u32 && *k == i / 64)
        );
        let mut w: Vec<u32> = (0..777).collect();
        for_each_mut(&mut w, |x| *x *= 3);
        assert!(w.iter().enumerate().all(|(i, x)| *x == 3 * i as u32));
        assert!(map_range(0, |i| i).is_empty());
        assert!(flat_map_chunks(&[] as &[u8], 8, |_, c| c.to_vec()).is_empty());
    }
}
