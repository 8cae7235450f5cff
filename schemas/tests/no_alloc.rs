//! Proves that `decode_imu_sample` does not touch the heap.
//!
//! A global allocator that counts allocations needs `unsafe impl GlobalAlloc`; the workspace
//! denies `unsafe_code`, so it is allowed in this one test file only. The impl just forwards
//! to the system allocator.
// Tests: a panic is a failure, and round trips must be bit-exact, so exact float
// comparison is the point.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::float_cmp)]
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use imurig_schemas::{Header, Imu, Message, decode_imu_sample};

struct Counting;

thread_local! {
    // Per thread, so allocations by the test harness's other threads are not counted.
    // A const-initialised Cell needs no allocation and no destructor.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

fn count() {
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

// SAFETY: every method forwards to `System` with the caller's arguments unchanged.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn decode_imu_sample_does_not_allocate() {
    let bytes = Imu::new(
        Header::new(1_234_567_890, "imu_with_a_long_name"),
        [1.0, 2.0, 3.0],
        [4.0, 5.0, 6.0],
    )
    .to_cdr();
    // The counter itself must be able to see an allocation.
    let before = allocations();
    let v = std::hint::black_box(vec![1u8; 16]);
    assert!(
        allocations() > before,
        "the counting allocator is not installed"
    );
    drop(v);

    let before = allocations();
    let mut sum = 0.0;
    for _ in 0..1000 {
        let s = decode_imu_sample(std::hint::black_box(&bytes)).unwrap();
        sum += s.accel_mps2[2] + s.gyro_radps[0] + s.frame_id.len() as f64;
    }
    let after = allocations();
    assert_eq!(
        after - before,
        0,
        "decode_imu_sample allocated {} times",
        after - before
    );
    assert_eq!(sum, 1000.0 * (3.0 + 4.0 + 20.0));
}
