//! Out of memory as an error, not an abort. The system allocator, with one
//! change: when an allocation fails (an address-space limit, `ulimit -v`; a
//! cgroup's memory), the process says so on stderr — what it was doing,
//! the bytes it asked for and the limit — and exits 1, where Rust's default
//! prints "memory allocation of N bytes failed" and aborts (exit 134, a core
//! dump). Nothing is formatted on the heap: the message is written from a
//! stack buffer.
//!
//! The library does not install it; the binary does (`main.rs`).

use std::alloc::{GlobalAlloc, Layout, System};
use std::io::Write as _;
use std::sync::atomic::{AtomicPtr, AtomicUsize, Ordering};

/// The system allocator, reporting failure ([module docs](self)).
pub struct Reporting;

// SAFETY: every call goes to `System` with the caller's arguments; only a
// null result is acted on, by ending the process.
unsafe impl GlobalAlloc for Reporting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract, passed on.
        let p = unsafe { System.alloc(layout) };
        if p.is_null() {
            out_of_memory(layout.size());
        }
        p
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: as `alloc`.
        let p = unsafe { System.alloc_zeroed(layout) };
        if p.is_null() {
            out_of_memory(layout.size());
        }
        p
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: as `alloc`.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if p.is_null() {
            out_of_memory(new_size);
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as `alloc`.
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// What the process is doing, for the message ("reading r.rrd"): a leaked
/// string, set once or twice per command.
static ACTIVITY: AtomicPtr<u8> = AtomicPtr::new(std::ptr::null_mut());
static ACTIVITY_LEN: AtomicUsize = AtomicUsize::new(0);

/// Names what the process does from now on, for an out-of-memory message.
pub fn doing(what: String) {
    let leaked: &'static str = Box::leak(what.into_boxed_str());
    ACTIVITY_LEN.store(0, Ordering::SeqCst);
    ACTIVITY.store(leaked.as_ptr() as *mut u8, Ordering::SeqCst);
    ACTIVITY_LEN.store(leaked.len(), Ordering::SeqCst);
}

fn out_of_memory(bytes: usize) -> ! {
    let mut buf = [0u8; 512];
    let mut w = &mut buf[..];
    let ptr = ACTIVITY.load(Ordering::SeqCst);
    let len = ACTIVITY_LEN.load(Ordering::SeqCst);
    let activity = if ptr.is_null() || len == 0 {
        "running"
    } else {
        // SAFETY: `doing` stored a leaked (never freed) str of this length
        // at this address, the length last.
        unsafe { std::str::from_utf8_unchecked(std::slice::from_raw_parts(ptr, len)) }
    };
    let _ = write!(
        w,
        "error: out of memory while {activity}: an allocation of {bytes} bytes failed"
    );
    // SAFETY: getrlimit writes only into the zeroed struct it is given.
    let limit = unsafe {
        let mut r: libc::rlimit = std::mem::zeroed();
        (libc::getrlimit(libc::RLIMIT_AS, &mut r) == 0 && r.rlim_cur != libc::RLIM_INFINITY)
            .then_some(r.rlim_cur)
    };
    let _ = match limit {
        Some(l) => writeln!(
            w,
            " (the address-space limit, `ulimit -v`, is {} MB: raise it, or read a smaller recording)",
            l / 1_000_000
        ),
        None => writeln!(w, " (the machine's memory is exhausted)"),
    };
    let used = 512 - w.len();
    // SAFETY: write(2) of the filled part of a stack buffer, then _exit(2),
    // which runs no destructor and allocates nothing.
    unsafe {
        libc::write(2, buf.as_ptr().cast(), used);
        libc::_exit(1)
    }
}
