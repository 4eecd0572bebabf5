//! Deep trees on a roomy stack.
//!
//! serde's readers and writers and the shape builder recurse once or twice per
//! level of the tree, with frames of tens of kilobytes in unoptimized builds.
//! Trees deeper than a few levels are therefore handled on a helper thread with
//! a large stack, so that [`MAX_DEPTH`](crate::MAX_DEPTH) levels fit whatever
//! thread the caller is on (test threads and thread pools have 2 MiB).

/// Depth up to which work runs on the caller's own stack.
const INLINE_DEPTH: usize = 8;

/// Stack size of the helper thread (address space; only what is used is touched).
const DEEP_STACK: usize = 64 << 20;

/// Runs `f`, on a helper thread with a large stack when `depth` is large; the
/// error says why no such thread could be started.
pub(crate) fn with_stack_for<T: Send>(
    depth: usize,
    f: impl FnOnce() -> T + Send,
) -> Result<T, String> {
    if depth <= INLINE_DEPTH {
        return Ok(f());
    }
    std::thread::scope(|scope| {
        let handle = std::thread::Builder::new()
            .name("sdfray-scene".into())
            .stack_size(DEEP_STACK)
            .spawn_scoped(scope, f)
            .map_err(|e| {
                format!("the tree is {depth} levels deep, and no thread with a stack large enough for it could be started: {e}")
            })?;
        // `f` does not panic; should it, the panic goes on in the caller.
        handle
            .join()
            .map_err(|panic| std::panic::resume_unwind(panic))
    })
}
