//! Device-side timing from timestamp queries, where the adapter offers
//! `wgpu::Features::TIMESTAMP_QUERY`: every compute pass of a chunk writes a
//! timestamp at its beginning and its end; the pairs are resolved into a
//! buffer and copied to a staging buffer in the chunk's command buffer, and
//! read back with the chunk's results (no extra wait). A chunk's device
//! compute time is the sum over its passes of end − begin, converted with
//! the queue's timestamp period ([`ticks_to_seconds`]).
//!
//! Passes only: the copies to staging, the signal uploads and the host's
//! submission and wait are not in it, so it is at most the host-measured
//! compute time of the same chunks.

use crate::cwt::gpu::context::GpuContext;

/// Seconds of `ticks` timestamp ticks of `period_ns` nanoseconds each
/// (`wgpu::Queue::get_timestamp_period`).
pub fn ticks_to_seconds(ticks: u64, period_ns: f32) -> f64 {
    ticks as f64 * period_ns as f64 * 1e-9
}

/// The device time (s) of a chunk's passes from its resolved timestamps:
/// `[begin0, end0, begin1, end1, …]`. A pair whose end precedes its begin
/// (a counter reset) counts 0.
pub fn passes_seconds(stamps: &[u64], period_ns: f32) -> f64 {
    let ticks: u64 = stamps
        .chunks_exact(2)
        .map(|p| p[1].saturating_sub(p[0]))
        .sum();
    ticks_to_seconds(ticks, period_ns)
}

/// The query set of a chunk and its resolve buffer.
pub struct PassTimer {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    /// Queries in `set` (two per pass).
    capacity: u32,
    /// Queries written by the chunk being recorded.
    used: u32,
    /// Nanoseconds per tick.
    period_ns: f32,
}

/// The most passes one chunk records (a query set holds at most 4096
/// queries; a chunk records a few passes per FFT group).
pub const MAX_PASSES: u32 = 1024;

impl PassTimer {
    /// A timer for `ctx`, or `None` when the device has no timestamp queries.
    pub fn new(ctx: &GpuContext) -> Option<Self> {
        if !ctx.timestamps {
            return None;
        }
        let mut t = PassTimer {
            set: Self::query_set(ctx, 2),
            resolve: Self::resolve_buffer(ctx, 2),
            capacity: 2,
            used: 0,
            period_ns: ctx.queue.get_timestamp_period(),
        };
        t.begin(ctx, 8);
        Some(t)
    }

    fn query_set(ctx: &GpuContext, count: u32) -> wgpu::QuerySet {
        ctx.device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("driveby pass timestamps"),
            ty: wgpu::QueryType::Timestamp,
            count,
        })
    }

    fn resolve_buffer(ctx: &GpuContext, count: u32) -> wgpu::Buffer {
        ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("driveby timestamps resolve"),
            size: count as u64 * wgpu::QUERY_SIZE as u64,
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        })
    }

    /// Starts a chunk of at most `passes` passes (capped at [`MAX_PASSES`]).
    pub fn begin(&mut self, ctx: &GpuContext, passes: usize) {
        self.used = 0;
        let want = 2 * (passes as u32).clamp(1, MAX_PASSES);
        if want > self.capacity {
            self.set = Self::query_set(ctx, want);
            self.resolve = Self::resolve_buffer(ctx, want);
            self.capacity = want;
        }
    }

    /// The timestamp writes of the next pass, `None` once the chunk's
    /// queries are used up (that pass then goes untimed).
    pub fn next_pass(&mut self) -> Option<wgpu::ComputePassTimestampWrites<'_>> {
        if self.used + 2 > self.capacity {
            return None;
        }
        let b = self.used;
        self.used += 2;
        Some(wgpu::ComputePassTimestampWrites {
            query_set: &self.set,
            beginning_of_pass_write_index: Some(b),
            end_of_pass_write_index: Some(b + 1),
        })
    }

    /// Records the resolve of the chunk's queries and their copy into
    /// `staging` (at least [`bytes`](Self::bytes) long).
    pub fn resolve(&self, encoder: &mut wgpu::CommandEncoder, staging: &wgpu::Buffer) {
        if self.used == 0 {
            return;
        }
        encoder.resolve_query_set(&self.set, 0..self.used, &self.resolve, 0);
        encoder.copy_buffer_to_buffer(&self.resolve, 0, staging, 0, self.bytes());
    }

    /// Bytes of the chunk's resolved queries (0: no pass was timed).
    pub fn bytes(&self) -> u64 {
        self.used as u64 * wgpu::QUERY_SIZE as u64
    }

    /// Nanoseconds per tick.
    pub fn period_ns(&self) -> f32 {
        self.period_ns
    }
}
