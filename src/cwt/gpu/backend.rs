//! [`GpuBackend`]: the batched transform and the device-side maps, with
//! chunking, staging readback, timings and the CPU fallback.

use std::collections::HashMap;
use std::ops::Range;
use std::sync::{mpsc, Arc};
use std::time::Instant;

use crate::cwt::gpu::bindings::{BindCache, Layout, ParamSlots};
use crate::cwt::gpu::calibration::{self, Calibration};
use crate::cwt::gpu::context::{storage_entry, uniform_entry, AdapterSummary, GpuContext};
use crate::cwt::gpu::fft::{self, DevicePlan, GpuCost, STATED_COST};
use crate::cwt::gpu::kernels::{key_of, DiffKernels, KernelKey};
use crate::cwt::gpu::timestamps::{self, PassTimer};
use crate::cwt::gpu::types::{
    CwtParams, FftParams, GpuPeak, MapsParams, CWT_TILE, MAPS_WORKGROUP, MAX_WORKGROUPS_PER_DIM,
};
use crate::cwt::maps::{self, MapPeak, MapReductions, MapShape};
use crate::cwt::prepare_signal;
use crate::error::{Error, Result};

/// Seconds spent in each phase of the GPU work since the last reset
/// (wall-clock on the host). A chunk is one submission and one wait: the
/// signals are queued with `write_buffer`, the dispatches and the copies to
/// the staging buffers recorded in one command buffer.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct GpuTimings {
    /// Preparing and queueing signals (and kernels, spectra) for the device, s.
    pub upload_s: f64,
    /// From the submission to the end of the wait: the transfers queued
    /// with it, the dispatches and the copies to staging, s.
    pub compute_s: f64,
    /// Mapping the staging buffers and copying out, s.
    pub readback_s: f64,
    /// The device's own time in the compute passes (s), from timestamp
    /// queries ([`crate::cwt::gpu::timestamps`]): at most `compute_s`,
    /// which adds the transfers, the copies to staging and the host's
    /// submission and wait. `None` when the adapter has no timestamp
    /// queries (or they are switched off by
    /// [`GpuBackend::set_timestamps`]).
    pub device_compute_s: Option<f64>,
    /// Chunks processed on the device.
    pub chunks: usize,
}

/// One piece of a batch that fits the binding limit: signals
/// `signals` × scales `scales`.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Chunk {
    signals: Range<usize>,
    scales: Range<usize>,
}

/// Kernels of one set of scales, resident on the device.
struct UploadedKernels {
    key: KernelKey,
    kernels: Arc<DiffKernels>,
    taps: wgpu::Buffer,
}

/// The FFT pipelines of one size `M` (`shaders/fft.wgsl` instantiated).
struct FftPipelines {
    forward: wgpu::ComputePipeline,
    scales: wgpu::ComputePipeline,
}

/// One FFT group's tables on the device.
struct ResidentGroup {
    twiddles: wgpu::Buffer,
    pairs: wgpu::Buffer,
    spectra: wgpu::Buffer,
}

/// A [`DevicePlan`] resident on the device: the direct scales' table and
/// every group's twiddles, pair table and packed kernel spectra.
struct ResidentPlan {
    /// Kernels, signal length, largest FFT size, the cost constants' bits.
    key: (KernelKey, usize, usize, [u64; 5]),
    plan: Arc<DevicePlan>,
    direct_infos: wgpu::Buffer,
    groups: Vec<ResidentGroup>,
}

/// The GPU CWT backend. Create it once and reuse it: the device, the
/// pipelines, the last set of kernels and the work buffers are kept.
pub struct GpuBackend {
    ctx: Arc<GpuContext>,
    kernels: Option<UploadedKernels>,
    /// The device plan of the last (kernels, n) transformed.
    plan: Option<ResidentPlan>,
    /// The bind group layout of `fft.wgsl` (made on first use).
    fft_layout: Option<wgpu::BindGroupLayout>,
    /// FFT pipelines by size.
    fft_pipelines: HashMap<usize, FftPipelines>,
    /// A lower largest FFT size than the adapter's (tests; 0 = direct only).
    max_fft_override: Option<usize>,
    /// The cost model's constants for the per-scale choice.
    cost: GpuCost,
    /// The calibration they come from (`None`: the stated constants).
    calibration: Option<Calibration>,
    buffers: HashMap<&'static str, wgpu::Buffer>,
    /// The chunk's dispatch parameters, one uniform buffer at dynamic offsets.
    params: ParamSlots,
    /// Bind groups by the buffers they bind.
    binds: BindCache,
    /// Timestamp queries around the passes (`None`: unsupported or off).
    timer: Option<PassTimer>,
    chunk_limit: Option<u64>,
    timings: GpuTimings,
    fallback: Option<String>,
    inject_loss_after: Option<usize>,
    /// Bytes copied from the device to the host over the backend's life.
    bytes_read: u64,
    /// Where whole calls go after a device loss: the CPU backend, all threads.
    cpu: Option<crate::cwt::CpuBackend>,
}

impl std::fmt::Debug for GpuBackend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GpuBackend")
            .field("adapter", &self.ctx.adapter)
            .field("chunk_limit", &self.chunk_limit)
            .field("fallback", &self.fallback)
            .finish_non_exhaustive()
    }
}

fn check_batch(name: &str, len: usize, n: usize) -> Result<usize> {
    if n == 0 {
        return Err(Error::Input("empty signal".into()));
    }
    if len == 0 || !len.is_multiple_of(n) {
        return Err(Error::invalid(
            name,
            len,
            format!("must be a non-zero multiple of the signal length {n}"),
        ));
    }
    Ok(len / n)
}

impl GpuBackend {
    /// Opens the preferred adapter. Errors when there is none.
    pub fn new() -> Result<Self> {
        Ok(Self::with_context(Arc::new(GpuContext::new()?)))
    }

    /// Opens the preferred adapter; `Ok(None)` when there is none.
    pub fn try_new() -> Result<Option<Self>> {
        Ok(GpuContext::try_new()?.map(|c| Self::with_context(Arc::new(c))))
    }

    /// A backend on a context the caller made (e.g. shared between backends).
    pub fn with_context(ctx: Arc<GpuContext>) -> Self {
        GpuBackend {
            params: ParamSlots::new(&ctx),
            binds: BindCache::default(),
            timer: PassTimer::new(&ctx),
            ctx,
            kernels: None,
            plan: None,
            fft_layout: None,
            fft_pipelines: HashMap::new(),
            max_fft_override: None,
            cost: STATED_COST,
            calibration: None,
            buffers: HashMap::new(),
            chunk_limit: None,
            timings: GpuTimings::default(),
            fallback: None,
            inject_loss_after: None,
            bytes_read: 0,
            cpu: None,
        }
    }

    /// The adapter this backend runs on.
    pub fn adapter(&self) -> &AdapterSummary {
        &self.ctx.adapter
    }

    /// Caps every signal/coefficient buffer at `bytes` (below the adapter's
    /// limit), so that tests force chunking with small data. `None` restores
    /// the adapter's limit. The kernel table is not chunked and must fit the
    /// adapter's limit on its own.
    pub fn set_chunk_limit(&mut self, bytes: Option<u64>) {
        self.chunk_limit = bytes;
    }

    /// Caps the FFT size of the device plan below the adapter's workgroup
    /// limit (tests force overlap-save with small sizes; `Some(0)` makes
    /// every scale direct, the kernel of `shaders/cwt.wgsl` alone). `None`
    /// restores the adapter's limit.
    pub fn set_max_fft(&mut self, size: Option<usize>) {
        self.max_fft_override = size;
    }

    /// The largest FFT size of the device plan: the largest power of two
    /// whose complex f32 block fits the adapter's
    /// `max_compute_workgroup_storage_size` ([`fft::max_fft_size`], at most
    /// [`fft::FFT_CAP`]), or the lower cap of [`set_max_fft`](Self::set_max_fft).
    pub fn max_fft(&self) -> usize {
        let l = self.ctx.device.limits();
        let m = fft::max_fft_size(
            l.max_compute_workgroup_storage_size,
            l.max_compute_invocations_per_workgroup
                .min(l.max_compute_workgroup_size_x),
        );
        self.max_fft_override.map_or(m, |o| o.min(m))
    }

    /// The device plan (direct scales and FFT groups) of `kernels` on
    /// signals of `n` samples, as this backend would run it.
    pub fn device_plan(&self, kernels: &DiffKernels, n: usize) -> Result<DevicePlan> {
        DevicePlan::with_cost(kernels, n, self.max_fft(), &self.cost)
    }

    /// The cost constants of the per-scale choice (the stated ones unless
    /// a calibration or [`set_cost`](Self::set_cost) replaced them).
    pub fn cost(&self) -> GpuCost {
        self.cost
    }

    /// Chooses with `cost` from now on (checked by
    /// [`calibration::check_constants`]); forgets any calibration.
    pub fn set_cost(&mut self, cost: GpuCost) -> Result<()> {
        calibration::check_constants(&cost)?;
        self.cost = cost;
        self.calibration = None;
        Ok(())
    }

    /// Chooses with `cal`'s constants from now on (`None`: the stated
    /// ones). Refused, with both adapters named, when `cal` was measured
    /// on another adapter.
    pub fn set_calibration(&mut self, cal: Option<Calibration>) -> Result<()> {
        match cal {
            Some(c) => {
                c.check_adapter(&self.ctx.adapter)?;
                self.set_cost(c.file.constants)?;
                self.calibration = Some(c);
            }
            None => {
                self.cost = STATED_COST;
                self.calibration = None;
            }
        }
        Ok(())
    }

    /// What the manifest records of the cost model: the calibration's
    /// file, hash, adapter and constants, or "stated constants". Constants
    /// set by [`set_cost`](Self::set_cost) alone are recorded as such.
    pub fn cost_record(&self) -> serde_json::Value {
        match &self.calibration {
            Some(c) => c.record(),
            None if self.cost == STATED_COST => calibration::stated_record(),
            None => serde_json::json!({ "source": "set by the caller", "constants": self.cost }),
        }
    }

    /// The buffer size chunks are cut to (bytes).
    pub fn chunk_bytes(&self) -> u64 {
        let adapter = self.ctx.max_binding_bytes();
        self.chunk_limit.map_or(adapter, |l| l.min(adapter)).max(4)
    }

    /// Times the compute passes with timestamp queries (`true`, the default
    /// where the adapter offers them) or not. `true` on an adapter without
    /// them changes nothing: [`GpuTimings::device_compute_s`] stays `None`.
    pub fn set_timestamps(&mut self, on: bool) {
        self.timer = if on { PassTimer::new(&self.ctx) } else { None };
    }

    /// Whether the adapter offers timestamp queries (the device was opened with them).
    pub fn timestamps_supported(&self) -> bool {
        self.ctx.timestamps
    }

    /// Whether the passes are timed on the device (see [`set_timestamps`](Self::set_timestamps)).
    pub fn timestamps(&self) -> bool {
        self.timer.is_some()
    }

    /// Bind groups created over the backend's life and held now (the
    /// reuse of [`crate::cwt::gpu::bindings`]; tests check it).
    #[doc(hidden)]
    pub fn bind_groups(&self) -> (u64, usize) {
        (self.binds.created(), self.binds.len())
    }

    /// Time spent per phase since the last [`reset_timings`](Self::reset_timings).
    pub fn timings(&self) -> GpuTimings {
        self.timings
    }

    /// Zeroes the timings.
    pub fn reset_timings(&mut self) {
        self.timings = GpuTimings::default();
    }

    /// `Some(reason)` once the backend has fallen back to the CPU.
    pub fn fallback_reason(&self) -> Option<&str> {
        self.fallback.as_deref()
    }

    /// Test hook: destroys the device (a real "device lost") when the
    /// `chunks`-th device chunk is about to run, counting from 0 over the
    /// backend's life.
    #[doc(hidden)]
    pub fn inject_device_loss_after(&mut self, chunks: usize) {
        self.inject_loss_after = Some(chunks);
    }

    /// Whether the next chunk runs on the device (fires the injected loss).
    fn use_device(&mut self) -> bool {
        if self.fallback.is_some() {
            return false;
        }
        if self.inject_loss_after == Some(self.timings.chunks) {
            self.inject_loss_after = None;
            self.ctx.destroy_device();
        }
        true
    }

    fn fall_back(&mut self, e: Error) {
        eprintln!(
            "warning: GPU {} failed ({e}); continuing on the CPU, the failed chunk is recomputed there",
            self.ctx.adapter.name
        );
        self.fallback = Some(e.to_string());
    }

    /// The default-spec kernels (morl, precision 12) of `scales`; see
    /// [`kernels_for`](Self::kernels_for).
    pub fn kernels_for_scales(&mut self, scales: &[f64]) -> Result<Arc<DiffKernels>> {
        self.kernels_for(crate::cwt::KernelSpec::default(), scales)
    }

    /// The kernels of `spec` at `scales`, built from
    /// [`crate::cwt::kernel::filter_for`] and cached (the last set asked
    /// for stays resident on the device).
    pub fn kernels_for(
        &mut self,
        spec: crate::cwt::KernelSpec,
        scales: &[f64],
    ) -> Result<Arc<DiffKernels>> {
        if let Some(k) = self.resident(&key_of(spec, scales)) {
            return Ok(k);
        }
        let kernels = Arc::new(DiffKernels::from_spec(spec, scales)?);
        self.upload_kernels(kernels.clone())?;
        Ok(kernels)
    }

    /// The kernels of a plan (its taps, [`crate::cwt::CwtPlan::taps`]),
    /// cached like [`kernels_for`](Self::kernels_for).
    pub fn kernels_for_plan(&mut self, plan: &crate::cwt::CwtPlan) -> Result<Arc<DiffKernels>> {
        if let Some(k) = self.resident(&key_of(plan.spec(), plan.scales())) {
            return Ok(k);
        }
        let kernels = Arc::new(DiffKernels::from_plan(plan)?);
        self.upload_kernels(kernels.clone())?;
        Ok(kernels)
    }

    /// The resident kernels, if their key is `key`.
    fn resident(&self, key: &KernelKey) -> Option<Arc<DiffKernels>> {
        self.kernels
            .as_ref()
            .filter(|k| &k.key == key)
            .map(|k| k.kernels.clone())
    }

    /// Makes `kernels` the resident set (uploads them unless they already are).
    pub fn upload_kernels(&mut self, kernels: Arc<DiffKernels>) -> Result<()> {
        let key = kernels.key();
        if let Some(k) = &self.kernels {
            if k.key == key && Arc::ptr_eq(&k.kernels, &kernels) {
                return Ok(());
            }
        }
        let bytes = (kernels.packed.len() * 4) as u64;
        if bytes > self.ctx.max_binding_bytes() {
            return Err(Error::Unsupported(format!(
                "the kernel table ({bytes} bytes) exceeds the adapter's buffer limit ({} bytes); use fewer or smaller scales, or --backend cpu",
                self.ctx.max_binding_bytes()
            )));
        }
        let t = Instant::now();
        let taps = init_buffer(
            &self.ctx,
            "driveby kernels",
            bytemuck::cast_slice(&kernels.packed),
            wgpu::BufferUsages::STORAGE,
        );
        self.ctx.wait()?;
        self.timings.upload_s += t.elapsed().as_secs_f64();
        if let Some(old) = self.kernels.replace(UploadedKernels { key, kernels, taps }) {
            self.binds.forget(&old.taps);
        }
        Ok(())
    }

    /// A work buffer of at least `size` bytes, kept between calls.
    fn buffer(&mut self, name: &'static str, size: u64, usage: wgpu::BufferUsages) -> wgpu::Buffer {
        let size = size.max(4).next_multiple_of(4);
        if let Some(b) = self.buffers.get(name) {
            if b.size() >= size {
                return b.clone();
            }
        }
        let b = self.ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(name),
            size,
            usage,
            mapped_at_creation: false,
        });
        if let Some(old) = self.buffers.insert(name, b.clone()) {
            self.binds.forget(&old);
        }
        b
    }

    fn max_workgroups(&self) -> usize {
        self.ctx
            .device
            .limits()
            .max_compute_workgroups_per_dimension
            .min(MAX_WORKGROUPS_PER_DIM) as usize
    }

    /// Cuts a batch of `batch` signals × `n_scales` × `n` samples into
    /// chunks whose coefficient buffer fits [`chunk_bytes`](Self::chunk_bytes):
    /// whole signals when one signal's transform fits, else one signal's
    /// scales in pieces.
    ///
    /// `spectra` is the bytes of one signal's block spectra (the FFT
    /// path's scratch, which is not chunked by scales): it bounds the
    /// signals per chunk by the adapter's own binding limit.
    fn plan_chunks(
        &self,
        batch: usize,
        n_scales: usize,
        n: usize,
        spectra: u64,
    ) -> Result<Vec<Chunk>> {
        let cap = self.chunk_bytes() as usize;
        let max_wg = self.max_workgroups();
        let row = n * 4;
        let adapter = self.ctx.max_binding_bytes();
        if row > cap || n.div_ceil(CWT_TILE as usize) > max_wg || spectra > adapter {
            return Err(Error::Unsupported(format!(
                "a signal of {n} samples is too long for this GPU's buffers ({cap} bytes per chunk); use --backend cpu"
            )));
        }
        let by_spectra = adapter.checked_div(spectra).unwrap_or(u64::MAX) as usize;
        let map = n_scales * row;
        let mut chunks = Vec::new();
        if map <= cap {
            let per = (cap / map).min(max_wg).min(by_spectra).max(1);
            let mut s = 0;
            while s < batch {
                let e = (s + per).min(batch);
                chunks.push(Chunk {
                    signals: s..e,
                    scales: 0..n_scales,
                });
                s = e;
            }
        } else {
            let per = (cap / row).min(max_wg).max(1);
            for s in 0..batch {
                let mut c = 0;
                while c < n_scales {
                    let e = (c + per).min(n_scales);
                    chunks.push(Chunk {
                        signals: s..s + 1,
                        scales: c..e,
                    });
                    c = e;
                }
            }
        }
        Ok(chunks)
    }

    /// The §8 transform of a batch: `signals` is `[batch][n]`, `out` is
    /// `[batch][scale][n]` for the scales of `kernels`, f32. With `normalize`
    /// each signal is first divided by its standard deviation (on the host,
    /// in f64, like the CPU path). Chunks run on the device; after a device
    /// failure they run on the CPU mirror instead (see the module docs).
    pub fn transform_kernels_f32(
        &mut self,
        kernels: &Arc<DiffKernels>,
        n: usize,
        signals: &[f32],
        normalize: bool,
        out: &mut [f32],
    ) -> Result<()> {
        let batch = check_batch("signals length", signals.len(), n)?;
        let s = kernels.len();
        if out.len() != batch * s * n {
            return Err(Error::invalid(
                "output length",
                out.len(),
                format!("must be signals x scales x samples = {batch} x {s} x {n}"),
            ));
        }
        let x: Vec<Vec<f64>> = (0..batch)
            .map(|i| prepare_signal(i, &signals[i * n..(i + 1) * n], normalize))
            .collect::<Result<_>>()?;
        if self.fallback.is_none() {
            if let Err(e) = self
                .upload_kernels(kernels.clone())
                .and_then(|()| self.ensure_plan(kernels, n))
            {
                match e {
                    Error::Backend(_) => self.fall_back(e),
                    other => return Err(other),
                }
            }
        }
        let chunks = self.plan_chunks(batch, s, n, self.spectra_per_signal())?;
        for c in chunks {
            if self.use_device() {
                match self.device_transform_chunk(&x, n, &c, out) {
                    Ok(()) => continue,
                    Err(e) => self.fall_back(e),
                }
            }
            cpu_transform_chunk(kernels, &x, n, &c, out);
        }
        Ok(())
    }

    /// Queues `x` (rounded to f32) for `buf`; it reaches the device with
    /// the next submission, before that submission's commands.
    fn upload_signals(&mut self, buf: &wgpu::Buffer, x: &[Vec<f64>]) -> Result<()> {
        let t = Instant::now();
        let flat: Vec<f32> = x.iter().flat_map(|r| r.iter().map(|&v| v as f32)).collect();
        self.ctx
            .queue
            .write_buffer(buf, 0, bytemuck::cast_slice(&flat));
        self.timings.upload_s += t.elapsed().as_secs_f64();
        self.ctx.check()
    }

    /// Queues `data` for `buf` (see [`upload_signals`](Self::upload_signals)).
    fn upload_f32(&mut self, buf: &wgpu::Buffer, data: &[f32]) -> Result<()> {
        let t = Instant::now();
        self.ctx
            .queue
            .write_buffer(buf, 0, bytemuck::cast_slice(data));
        self.timings.upload_s += t.elapsed().as_secs_f64();
        self.ctx.check()
    }

    /// Bytes of one signal's block spectra in the resident plan (its
    /// largest group), 0 without FFT groups.
    fn spectra_per_signal(&self) -> u64 {
        self.plan.as_ref().map_or(0, |p| {
            p.plan
                .groups
                .iter()
                .map(|g| g.spectrum_bytes_per_signal())
                .max()
                .unwrap_or(0)
        })
    }

    /// The bind group layout of `fft.wgsl`, made on first use.
    fn fft_layout(&mut self) -> wgpu::BindGroupLayout {
        if let Some(l) = &self.fft_layout {
            return l.clone();
        }
        let layout = self
            .ctx
            .device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("driveby fft"),
                entries: &[
                    uniform_entry(0),
                    storage_entry(1, true),
                    storage_entry(2, true),
                    storage_entry(3, false),
                    storage_entry(4, true),
                    storage_entry(5, true),
                    storage_entry(6, false),
                ],
            });
        self.fft_layout = Some(layout.clone());
        layout
    }

    /// The forward and fused inverse pipelines of size `m`, made on first use.
    fn ensure_fft_pipelines(&mut self, m: usize) -> Result<()> {
        if self.fft_pipelines.contains_key(&m) {
            return Ok(());
        }
        let layout = self.fft_layout();
        let device = &self.ctx.device;
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("driveby fft"),
            source: wgpu::ShaderSource::Wgsl(fft::shader_source(m)?.into()),
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("driveby fft"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let make = |entry: &str| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("driveby fft"),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        let p = FftPipelines {
            forward: make("forward"),
            scales: make("scales"),
        };
        self.ctx.check()?;
        self.fft_pipelines.insert(m, p);
        Ok(())
    }

    /// Makes the device plan of `kernels` (resident) on `n` samples the
    /// resident plan: its tables uploaded, its pipelines built.
    fn ensure_plan(&mut self, kernels: &Arc<DiffKernels>, n: usize) -> Result<()> {
        let max_fft = self.max_fft();
        let c = &self.cost;
        let bits = [
            c.direct_per_mac,
            c.direct_per_output,
            c.fft_per_nlogn,
            c.fft_per_sample,
            c.fft_per_call,
        ]
        .map(f64::to_bits);
        let key = (kernels.key(), n, max_fft, bits);
        if self.plan.as_ref().is_some_and(|p| p.key == key) {
            return Ok(());
        }
        let t = Instant::now();
        let plan = Arc::new(DevicePlan::with_cost(kernels, n, max_fft, &self.cost)?);
        let limit = self.ctx.max_binding_bytes();
        for g in &plan.groups {
            let bytes = (g.spectra.len() * 8) as u64;
            if bytes > limit {
                return Err(Error::Unsupported(format!(
                    "the kernel spectra of an FFT group ({bytes} bytes) exceed the adapter's buffer limit ({limit} bytes); use fewer scales, or --backend cpu"
                )));
            }
            self.ensure_fft_pipelines(g.group.size)?;
        }
        let mut infos: Vec<_> = plan.direct.iter().map(|&i| kernels.infos[i]).collect();
        if infos.is_empty() {
            infos.push(kernels.infos[0]); // never dispatched; bindings cannot be empty
        }
        let direct_infos = init_buffer(
            &self.ctx,
            "driveby direct scale table",
            bytemuck::cast_slice(&infos),
            wgpu::BufferUsages::STORAGE,
        );
        let c32 = |v: &[realfft::num_complex::Complex<f64>]| -> Vec<f32> {
            v.iter().flat_map(|c| [c.re as f32, c.im as f32]).collect()
        };
        let groups = plan
            .groups
            .iter()
            .map(|g| {
                let init = |label, contents: &[u8]| {
                    init_buffer(&self.ctx, label, contents, wgpu::BufferUsages::STORAGE)
                };
                ResidentGroup {
                    twiddles: init(
                        "driveby fft twiddles",
                        bytemuck::cast_slice(&c32(&g.twiddles)),
                    ),
                    pairs: init("driveby fft pairs", bytemuck::cast_slice(&g.pair_table())),
                    spectra: init(
                        "driveby kernel spectra",
                        bytemuck::cast_slice(&c32(&g.spectra)),
                    ),
                }
            })
            .collect();
        self.ctx.check()?;
        self.timings.upload_s += t.elapsed().as_secs_f64();
        let old = self.plan.replace(ResidentPlan {
            key,
            plan,
            direct_infos,
            groups,
        });
        if let Some(old) = old {
            self.binds.forget(&old.direct_infos);
            for g in &old.groups {
                for b in [&g.twiddles, &g.pairs, &g.spectra] {
                    self.binds.forget(b);
                }
            }
        }
        Ok(())
    }

    /// Records the transform of `n_signals` signals of `signals` into the
    /// `coefs` rows of plan scales `scales` (`[signal][scale − start][n]`)
    /// with the resident plan: one direct dispatch for its direct scales in
    /// the range, a forward and a fused inverse dispatch per FFT group with
    /// a member there.
    fn encode_transform(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        signals: &wgpu::Buffer,
        coefs: &wgpu::Buffer,
        n: usize,
        n_signals: usize,
        scales: Range<usize>,
    ) -> Result<()> {
        let in_range = |i: &usize| scales.contains(i);
        let spectra_bytes = {
            let p = self
                .plan
                .as_ref()
                .ok_or_else(|| Error::Backend("device plan not made".into()))?;
            p.plan
                .groups
                .iter()
                .filter(|g| g.group.members.iter().any(in_range))
                .map(|g| g.spectrum_bytes_per_signal())
                .max()
                .unwrap_or(0)
        };
        let spectra = self.buffer(
            "driveby signal spectra",
            spectra_bytes * n_signals as u64,
            wgpu::BufferUsages::STORAGE,
        );
        let layout = self.fft_layout();
        let (k, rp) = match (&self.kernels, &self.plan) {
            (Some(k), Some(rp)) => (k, rp),
            _ => return Err(Error::Backend("kernels not uploaded".into())),
        };
        if rp.plan.n != n || rp.key.0 != k.key {
            return Err(Error::Backend(
                "the resident device plan belongs to other kernels".into(),
            ));
        }
        let device = &self.ctx.device;
        let ubuf = self.params.buffer()?;
        let out_rows = scales.len() as u32;
        let lo = rp.plan.direct.partition_point(|&i| i < scales.start);
        let hi = rp.plan.direct.partition_point(|&i| i < scales.end);
        if hi > lo {
            let params = CwtParams {
                n: n as u32,
                n_signals: n_signals as u32,
                scale_begin: lo as u32,
                n_scales: (hi - lo) as u32,
                out_rows,
                row_begin: scales.start as u32,
                _pad0: 0,
                _pad1: 0,
            };
            let offset = self.params.push(&params)?;
            let bind = self.binds.get(
                device,
                Layout::Cwt,
                &self.ctx.cwt_layout,
                &ubuf,
                &[&rp.direct_infos, &k.taps, signals, coefs],
            );
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("driveby cwt"),
                timestamp_writes: self.timer.as_mut().and_then(PassTimer::next_pass),
            });
            pass.set_pipeline(&self.ctx.cwt_pipeline);
            pass.set_bind_group(0, &bind, &[offset]);
            pass.dispatch_workgroups(
                n.div_ceil(CWT_TILE as usize) as u32,
                (hi - lo) as u32,
                n_signals as u32,
            );
        }
        for (g, res) in rp.plan.groups.iter().zip(&rp.groups) {
            if !g.group.members.iter().any(in_range) {
                continue;
            }
            let pipes = self
                .fft_pipelines
                .get(&g.group.size)
                .ok_or_else(|| Error::Backend("FFT pipeline missing".into()))?;
            let params = FftParams {
                n: n as u32,
                n_signals: n_signals as u32,
                blocks: g.group.blocks as u32,
                block_outputs: g.group.block_outputs as u32,
                lead: g.group.lead as u32,
                pair_begin: 0,
                out_rows,
                row_begin: scales.start as u32,
            };
            let offset = self.params.push(&params)?;
            let bind = self.binds.get(
                device,
                Layout::Fft,
                &layout,
                &ubuf,
                &[
                    &res.twiddles,
                    signals,
                    &spectra,
                    &res.pairs,
                    &res.spectra,
                    coefs,
                ],
            );
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("driveby fft"),
                timestamp_writes: self.timer.as_mut().and_then(PassTimer::next_pass),
            });
            pass.set_bind_group(0, &bind, &[offset]);
            pass.set_pipeline(&pipes.forward);
            pass.dispatch_workgroups(g.group.blocks as u32, n_signals as u32, 1);
            pass.set_pipeline(&pipes.scales);
            pass.dispatch_workgroups(
                g.pairs.len() as u32,
                g.group.blocks as u32,
                n_signals as u32,
            );
        }
        Ok(())
    }

    /// Passes (and dispatch parameter slots) a transform of the resident
    /// plan records at most: one direct pass and one per FFT group.
    fn transform_passes(&self) -> usize {
        1 + self.plan.as_ref().map_or(0, |p| p.groups.len())
    }

    /// Starts recording a chunk of at most `passes` passes: parameter slots
    /// and timestamp queries reserved, the parameter buffer grown if needed.
    fn begin_chunk(&mut self, passes: usize) {
        if let Some(old) = self.params.begin(&self.ctx, passes) {
            self.binds.forget(&old);
        }
        if let Some(t) = self.timer.as_mut() {
            t.begin(&self.ctx, passes);
        }
    }

    /// Records a copy of `bytes` of `src` into the staging buffer
    /// `staging_name` (made or grown as needed) and returns that buffer.
    fn encode_readback(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        src: &wgpu::Buffer,
        staging_name: &'static str,
        bytes: u64,
    ) -> wgpu::Buffer {
        let staging = self.buffer(
            staging_name,
            bytes,
            wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        );
        encoder.copy_buffer_to_buffer(src, 0, &staging, 0, bytes);
        staging
    }

    /// Submits `encoder` (dispatches and copies to staging), maps the first
    /// `bytes` of every staging buffer and waits once; then hands each
    /// buffer's values to `f` (with its index) as `T`. The submission and
    /// wait count as compute, the copying out as readback.
    fn submit_and_read<T: bytemuck::Pod>(
        &mut self,
        encoder: wgpu::CommandEncoder,
        staged: &[(wgpu::Buffer, u64)],
        mut f: impl FnMut(usize, &[T]),
    ) -> Result<()> {
        let mut encoder = encoder;
        // The chunk's pass timestamps travel with its results.
        let stamps = match &self.timer {
            Some(timer) if timer.bytes() > 0 => {
                let bytes = timer.bytes();
                let staging = self.buffer(
                    "driveby timestamps staging",
                    bytes,
                    wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                );
                if let Some(timer) = &self.timer {
                    timer.resolve(&mut encoder, &staging);
                }
                Some((staging, bytes))
            }
            _ => None,
        };
        let t = Instant::now();
        self.params.flush(&self.ctx);
        self.ctx.queue.submit([encoder.finish()]);
        let mut pending = Vec::with_capacity(staged.len() + 1);
        for (staging, bytes) in staged.iter().chain(&stamps) {
            let (tx, rx) = mpsc::channel();
            staging.map_async(wgpu::MapMode::Read, 0..*bytes, move |r| {
                let _ = tx.send(r);
            });
            pending.push(rx);
        }
        self.ctx.wait()?;
        self.timings.compute_s += t.elapsed().as_secs_f64();
        let t = Instant::now();
        let mut pending = pending.into_iter();
        for (i, ((staging, bytes), rx)) in staged.iter().zip(pending.by_ref()).enumerate() {
            let mapped = rx
                .recv()
                .map_err(|_| Error::Backend("GPU readback never completed".into()))?;
            mapped.map_err(|e| Error::Backend(format!("GPU readback failed: {e}")))?;
            {
                let view = staging
                    .get_mapped_range(0..*bytes)
                    .map_err(|e| Error::Backend(format!("GPU readback failed: {e}")))?;
                f(i, bytemuck::cast_slice(&view));
            }
            staging.unmap();
            self.bytes_read += bytes;
        }
        if let (Some((staging, bytes)), Some(rx)) = (&stamps, pending.next()) {
            let mapped = rx
                .recv()
                .map_err(|_| Error::Backend("GPU timestamp readback never completed".into()))?;
            mapped.map_err(|e| Error::Backend(format!("GPU timestamp readback failed: {e}")))?;
            let seconds = {
                let view = staging
                    .get_mapped_range(0..*bytes)
                    .map_err(|e| Error::Backend(format!("GPU timestamp readback failed: {e}")))?;
                let period = self.timer.as_ref().map_or(0.0, PassTimer::period_ns);
                timestamps::passes_seconds(bytemuck::cast_slice(&view), period)
            };
            staging.unmap();
            *self.timings.device_compute_s.get_or_insert(0.0) += seconds;
        }
        self.ctx.check()?;
        self.timings.readback_s += t.elapsed().as_secs_f64();
        Ok(())
    }

    /// The host–device read-back bandwidth (bytes/s, best of `repeats`
    /// after one warm-up): a device buffer of `bytes` (capped at the
    /// binding limit) copied to a staging buffer, mapped and copied out, as
    /// a transform chunk's coefficients are. For `scripts/gpu-check.sh`,
    /// which compares the transform's read-back rate with it.
    pub fn measure_readback(&mut self, bytes: u64, repeats: usize) -> Result<f64> {
        let bytes = bytes.min(self.ctx.max_binding_bytes()).max(4) / 4 * 4;
        let src = self.buffer(
            "driveby coefficients",
            bytes,
            wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_SRC
                | wgpu::BufferUsages::COPY_DST,
        );
        let mut host = vec![0u8; bytes as usize];
        let mut best = f64::INFINITY;
        for rep in 0..=repeats.max(1) {
            let mut encoder =
                self.ctx
                    .device
                    .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                        label: Some("driveby readback probe"),
                    });
            let staging = self.encode_readback(&mut encoder, &src, "driveby staging", bytes);
            let t = Instant::now();
            self.submit_and_read::<u8>(encoder, &[(staging, bytes)], |_, d| {
                let len = host.len();
                host.copy_from_slice(&d[..len]);
            })?;
            if rep > 0 {
                best = best.min(t.elapsed().as_secs_f64());
            }
        }
        Ok(bytes as f64 / best)
    }

    /// One chunk of a transform: signals queued, dispatches and the copy
    /// to staging in one command buffer, one submission, one wait.
    fn device_transform_chunk(
        &mut self,
        x: &[Vec<f64>],
        n: usize,
        c: &Chunk,
        out: &mut [f32],
    ) -> Result<()> {
        let ns = c.signals.len();
        let cs = c.scales.len();
        let total_scales = self.kernels.as_ref().map_or(0, |k| k.kernels.len());
        let in_bytes = (ns * n * 4) as u64;
        let out_bytes = (ns * cs * n * 4) as u64;
        let sig_buf = self.buffer(
            "driveby signals",
            in_bytes,
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        );
        let coef_buf = self.buffer(
            "driveby coefficients",
            out_bytes,
            wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_SRC
                | wgpu::BufferUsages::COPY_DST,
        );
        self.upload_signals(&sig_buf, &x[c.signals.clone()])?;
        self.begin_chunk(self.transform_passes());
        let mut encoder = self
            .ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("driveby cwt"),
            });
        self.encode_transform(&mut encoder, &sig_buf, &coef_buf, n, ns, c.scales.clone())?;
        let staging = self.encode_readback(&mut encoder, &coef_buf, "driveby staging", out_bytes);
        let sig0 = c.signals.start;
        let scales = c.scales.clone();
        self.submit_and_read::<f32>(encoder, &[(staging, out_bytes)], |_, data| {
            for i in 0..ns {
                let dst = ((sig0 + i) * total_scales + scales.start) * n;
                out[dst..dst + cs * n].copy_from_slice(&data[i * cs * n..(i + 1) * cs * n]);
            }
        })?;
        self.timings.chunks += 1;
        Ok(())
    }

    /// Difference maps and reductions of transforms the caller already has:
    /// `references` (1 map, or one per other map) and `others`, both
    /// `[map][scale][sample]` of `shape`. Same rules and results as
    /// [`maps::diff_reduce`] (identical input gives identical output); only
    /// the reductions (and `maps_out` when given) come back.
    pub fn diff_reduce_transforms(
        &mut self,
        references: &[f32],
        others: &[f32],
        shape: MapShape,
        band: Range<usize>,
        mut maps_out: Option<&mut [f32]>,
    ) -> Result<Vec<MapReductions>> {
        let len = shape.len();
        let n_refs = check_batch("references length", references.len(), len)?;
        let n_others = check_batch("others length", others.len(), len)?;
        maps::check_pairing(n_refs, n_others)?;
        shape.check_band(&band)?;
        check_maps_out(maps_out.as_deref(), others.len())?;
        let per = self.maps_per_chunk(shape)?;
        let pairwise = n_refs > 1;
        let mut result = Vec::with_capacity(n_others);
        let mut ref_resident = false;
        let mut m0 = 0;
        while m0 < n_others {
            let m1 = (m0 + per).min(n_others);
            let refs = if pairwise {
                &references[m0 * len..m1 * len]
            } else {
                references
            };
            let oth = &others[m0 * len..m1 * len];
            let chunk_maps = maps_out.as_deref_mut().map(|o| &mut o[m0 * len..m1 * len]);
            if self.use_device() {
                let ctx_chunk = DeviceMapsInput::Transforms {
                    refs,
                    others: oth,
                    upload_refs: pairwise || !ref_resident,
                };
                let mut staged = chunk_maps.as_ref().map(|o| vec![0.0; o.len()]);
                match self.device_maps_chunk(
                    ctx_chunk,
                    m1 - m0,
                    pairwise,
                    shape,
                    &band,
                    staged.as_deref_mut(),
                ) {
                    Ok(r) => {
                        if let (Some(dst), Some(src)) = (chunk_maps, staged) {
                            dst.copy_from_slice(&src);
                        }
                        ref_resident = true;
                        result.extend(r);
                        m0 = m1;
                        continue;
                    }
                    Err(e) => self.fall_back(e),
                }
            }
            result.extend(maps::diff_reduce(
                refs,
                oth,
                shape,
                band.clone(),
                chunk_maps,
            )?);
            m0 = m1;
        }
        Ok(result)
    }

    /// Transforms reference and other signals on the device and reduces
    /// their difference maps there, reading back only the reductions (and
    /// the maps, when `maps_out` is given: `[other][scale][sample]`).
    /// `references` holds 1 signal or one per other signal, each of `n`
    /// samples; normalisation as in [`transform_kernels_f32`](Self::transform_kernels_f32).
    #[allow(clippy::too_many_arguments)]
    pub fn diff_reduce_signals(
        &mut self,
        kernels: &Arc<DiffKernels>,
        n: usize,
        references: &[f32],
        others: &[f32],
        normalize: bool,
        band: Range<usize>,
        mut maps_out: Option<&mut [f32]>,
    ) -> Result<Vec<MapReductions>> {
        let n_refs = check_batch("references length", references.len(), n)?;
        let n_others = check_batch("others length", others.len(), n)?;
        maps::check_pairing(n_refs, n_others)?;
        let shape = MapShape {
            n_scales: kernels.len(),
            n,
        };
        let len = shape.len();
        shape.check_band(&band)?;
        check_maps_out(maps_out.as_deref(), n_others * len)?;
        let xr: Vec<Vec<f64>> = (0..n_refs)
            .map(|i| prepare_signal(i, &references[i * n..(i + 1) * n], normalize))
            .collect::<Result<_>>()?;
        let xo: Vec<Vec<f64>> = (0..n_others)
            .map(|i| prepare_signal(i, &others[i * n..(i + 1) * n], normalize))
            .collect::<Result<_>>()?;
        let pairwise = n_refs > 1;
        if self.fallback.is_none() {
            if let Err(e) = self
                .upload_kernels(kernels.clone())
                .and_then(|()| self.ensure_plan(kernels, n))
            {
                match e {
                    Error::Backend(_) => self.fall_back(e),
                    other => return Err(other),
                }
            }
        }
        // The signal spectra of a chunk's others (and references) must fit
        // the adapter's binding limit too.
        let by_spectra = self
            .ctx
            .max_binding_bytes()
            .checked_div(self.spectra_per_signal())
            .map_or(usize::MAX, |v| v as usize);
        let per = self.maps_per_chunk(shape)?.min(by_spectra).max(1);
        let mut result = Vec::with_capacity(n_others);
        let mut ref_resident = false;
        let mut cpu_ref: Option<Vec<f32>> = None;
        let mut m0 = 0;
        while m0 < n_others {
            let m1 = (m0 + per).min(n_others);
            let refs = if pairwise { &xr[m0..m1] } else { &xr[..] };
            let oth = &xo[m0..m1];
            let chunk_maps = maps_out.as_deref_mut().map(|o| &mut o[m0 * len..m1 * len]);
            if self.use_device() {
                let input = DeviceMapsInput::Signals {
                    refs,
                    others: oth,
                    n,
                    upload_refs: pairwise || !ref_resident,
                };
                let mut staged = chunk_maps.as_ref().map(|o| vec![0.0; o.len()]);
                match self.device_maps_chunk(
                    input,
                    m1 - m0,
                    pairwise,
                    shape,
                    &band,
                    staged.as_deref_mut(),
                ) {
                    Ok(r) => {
                        if let (Some(dst), Some(src)) = (chunk_maps, staged) {
                            dst.copy_from_slice(&src);
                        }
                        ref_resident = true;
                        result.extend(r);
                        m0 = m1;
                        continue;
                    }
                    Err(e) => self.fall_back(e),
                }
            }
            // CPU: transform the chunk (and the reference) with the mirror, then reduce.
            let all = Chunk {
                signals: 0..oth.len(),
                scales: 0..shape.n_scales,
            };
            let mut wo = vec![0.0; oth.len() * len];
            cpu_transform_chunk(kernels, oth, n, &all, &mut wo);
            let wr = if pairwise {
                let mut wr = vec![0.0; refs.len() * len];
                cpu_transform_chunk(
                    kernels,
                    refs,
                    n,
                    &Chunk {
                        signals: 0..refs.len(),
                        scales: 0..shape.n_scales,
                    },
                    &mut wr,
                );
                wr
            } else {
                cpu_ref
                    .get_or_insert_with(|| {
                        let mut wr = vec![0.0; len];
                        cpu_transform_chunk(
                            kernels,
                            refs,
                            n,
                            &Chunk {
                                signals: 0..1,
                                scales: 0..shape.n_scales,
                            },
                            &mut wr,
                        );
                        wr
                    })
                    .clone()
            };
            result.extend(maps::diff_reduce(
                &wr,
                &wo,
                shape,
                band.clone(),
                chunk_maps,
            )?);
            m0 = m1;
        }
        Ok(result)
    }

    /// Maps per chunk: the others' (and, pairwise, the references')
    /// coefficients of a chunk must each fit the chunk limit.
    fn maps_per_chunk(&self, shape: MapShape) -> Result<usize> {
        let cap = self.chunk_bytes() as usize;
        let map = shape.len() * 4;
        if map > cap {
            return Err(Error::Unsupported(format!(
                "one map of {} x {} coefficients ({map} bytes) exceeds this GPU's buffer limit ({cap} bytes); use --backend cpu",
                shape.n_scales, shape.n
            )));
        }
        // Peaks are 16 bytes per map; the chunk's maps bound that too.
        Ok((cap / map).min(cap / 16).min(self.max_workgroups()).max(1))
    }

    #[allow(clippy::too_many_arguments)]
    fn device_maps_chunk(
        &mut self,
        input: DeviceMapsInput<'_>,
        n_maps: usize,
        pairwise: bool,
        shape: MapShape,
        band: &Range<usize>,
        maps_out: Option<&mut [f32]>,
    ) -> Result<Vec<MapReductions>> {
        let len = shape.len();
        let map_bytes = (len * 4) as u64;
        let n_ref_maps = if pairwise { n_maps } else { 1 };
        let storage = wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_DST
            | wgpu::BufferUsages::COPY_SRC;
        let ref_coefs = self.buffer(
            "driveby reference coefficients",
            n_ref_maps as u64 * map_bytes,
            storage,
        );
        let oth_coefs = self.buffer("driveby coefficients", n_maps as u64 * map_bytes, storage);
        let maps_buf = self.buffer(
            "driveby maps",
            if maps_out.is_some() {
                n_maps as u64 * map_bytes
            } else {
                4
            },
            storage,
        );
        let peak_bytes = (n_maps * 2 * std::mem::size_of::<GpuPeak>()) as u64;
        let peaks_buf = self.buffer("driveby peaks", peak_bytes, storage);
        // Two transforms (others, references) and the maps pass at most.
        self.begin_chunk(2 * self.transform_passes() + 1);

        let mut encoder = self
            .ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("driveby maps"),
            });
        match input {
            DeviceMapsInput::Transforms {
                refs,
                others,
                upload_refs,
            } => {
                if upload_refs {
                    self.upload_f32(&ref_coefs, refs)?;
                }
                self.upload_f32(&oth_coefs, others)?;
            }
            DeviceMapsInput::Signals {
                refs,
                others,
                n,
                upload_refs,
            } => {
                let sig_bytes = (n_maps * n * 4) as u64;
                let oth_sig = self.buffer(
                    "driveby signals",
                    sig_bytes,
                    wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                );
                self.upload_signals(&oth_sig, others)?;
                self.encode_transform(
                    &mut encoder,
                    &oth_sig,
                    &oth_coefs,
                    n,
                    others.len(),
                    0..shape.n_scales,
                )?;
                if upload_refs {
                    let ref_sig = self.buffer(
                        "driveby reference signals",
                        (refs.len() * n * 4) as u64,
                        wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                    );
                    self.upload_signals(&ref_sig, refs)?;
                    self.encode_transform(
                        &mut encoder,
                        &ref_sig,
                        &ref_coefs,
                        n,
                        refs.len(),
                        0..shape.n_scales,
                    )?;
                }
            }
        }
        let params = MapsParams {
            map_len: len as u32,
            n: shape.n as u32,
            n_maps: n_maps as u32,
            pairwise: pairwise as u32,
            band_begin: band.start as u32,
            band_end: band.end as u32,
            write_maps: maps_out.is_some() as u32,
            _pad: 0,
        };
        {
            let ubuf = self.params.buffer()?;
            let offset = self.params.push(&params)?;
            let bind = self.binds.get(
                &self.ctx.device,
                Layout::Maps,
                &self.ctx.maps_layout,
                &ubuf,
                &[&ref_coefs, &oth_coefs, &maps_buf, &peaks_buf],
            );
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("driveby maps"),
                timestamp_writes: self.timer.as_mut().and_then(PassTimer::next_pass),
            });
            pass.set_pipeline(&self.ctx.maps_pipeline);
            pass.set_bind_group(0, &bind, &[offset]);
            pass.dispatch_workgroups(n_maps as u32, 1, 1);
        }
        debug_assert_eq!(MAPS_WORKGROUP, 256);
        let mut staged = vec![(
            self.encode_readback(
                &mut encoder,
                &peaks_buf,
                "driveby peaks staging",
                peak_bytes,
            ),
            peak_bytes,
        )];
        let maps_bytes = n_maps as u64 * map_bytes;
        if maps_out.is_some() {
            staged.push((
                self.encode_readback(&mut encoder, &maps_buf, "driveby staging", maps_bytes),
                maps_bytes,
            ));
        }
        let mut peaks: Vec<GpuPeak> = Vec::new();
        let mut maps_out = maps_out;
        self.submit_and_read::<u8>(encoder, &staged, |i, bytes| {
            if i == 0 {
                peaks.extend_from_slice(&bytemuck::cast_slice::<u8, GpuPeak>(bytes)[..n_maps * 2]);
            } else if let Some(out) = maps_out.as_deref_mut() {
                out.copy_from_slice(&bytemuck::cast_slice::<u8, f32>(bytes)[..out.len()]);
            }
        })?;
        self.timings.chunks += 1;
        let to_peak = |p: &GpuPeak| MapPeak {
            value: p.value,
            scale_index: p.index as usize / shape.n,
            sample: p.index as usize % shape.n,
        };
        Ok(peaks
            .chunks_exact(2)
            .map(|pair| MapReductions {
                peak: to_peak(&pair[0]),
                band_peak: to_peak(&pair[1]),
            })
            .collect())
    }
}

/// What one maps chunk starts from.
enum DeviceMapsInput<'a> {
    /// Coefficients the caller computed.
    Transforms {
        refs: &'a [f32],
        others: &'a [f32],
        upload_refs: bool,
    },
    /// Signals (already normalised) to transform on the device first.
    Signals {
        refs: &'a [Vec<f64>],
        others: &'a [Vec<f64>],
        n: usize,
        upload_refs: bool,
    },
}

fn check_maps_out(maps_out: Option<&[f32]>, want: usize) -> Result<()> {
    match maps_out {
        Some(o) if o.len() != want => Err(Error::invalid(
            "maps output length",
            o.len(),
            format!("must be others x scales x samples = {want}"),
        )),
        _ => Ok(()),
    }
}

/// A buffer holding `contents`: made unmapped and filled through the queue
/// (no mapping at creation, so a lost device reports an error at the next
/// wait instead of panicking here).
fn init_buffer(
    ctx: &GpuContext,
    label: &str,
    contents: &[u8],
    usage: wgpu::BufferUsages,
) -> wgpu::Buffer {
    let b = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: (contents.len() as u64).max(4).next_multiple_of(4),
        usage: usage | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    ctx.queue.write_buffer(&b, 0, contents);
    b
}

/// The CPU mirror of one chunk, into the batch-shaped `out`
/// (`[signal][scale][n]` over all of `kernels`' scales, indexed from the
/// chunk's signals relative to `x`).
fn cpu_transform_chunk(
    kernels: &DiffKernels,
    x: &[Vec<f64>],
    n: usize,
    c: &Chunk,
    out: &mut [f32],
) {
    let s = kernels.len();
    for i in c.signals.clone() {
        for j in c.scales.clone() {
            let dst = (i * s + j) * n;
            kernels.mirror_row(j, &x[i], &mut out[dst..dst + n]);
        }
    }
}

impl GpuBackend {
    /// The CPU backend that takes whole calls once the device is lost.
    fn cpu(&mut self) -> &mut crate::cwt::CpuBackend {
        self.cpu.get_or_insert_with(crate::cwt::CpuBackend::new)
    }

    /// ΔW rows `row` of pairs (reference `refs[m]`, other `others[m]`),
    /// `[pair][n]`, by the host mirror of the device kernels (f64
    /// accumulation, f32 result): the location estimate's input for maps
    /// whose coefficients stay on the device. `refs = None`: the others are
    /// already difference signals (a zero reference), so ΔW is their row.
    fn mirror_diff_rows(
        kernels: &DiffKernels,
        refs: Option<&[Vec<f64>]>,
        others: &[Vec<f64>],
        rows: &[usize],
        n: usize,
    ) -> Vec<Vec<f32>> {
        use rayon::prelude::*;
        (0..others.len())
            .into_par_iter()
            .map(|m| {
                let mut a = vec![0.0f32; n];
                kernels.mirror_row(rows[m], &others[m], &mut a);
                if let Some(refs) = refs {
                    let mut b = vec![0.0f32; n];
                    kernels.mirror_row(rows[m], &refs[m], &mut b);
                    a.iter_mut().zip(&b).for_each(|(x, y)| *x -= y);
                }
                a
            })
            .collect()
    }
}

impl crate::cwt::CwtBackend for GpuBackend {
    /// "gpu: <adapter> (<api>, <type>[, software adapter])": names the
    /// adapter, and the cost model when it is not the stated one (it picks
    /// direct or FFT per scale, so results differ at rounding level: a
    /// resumed study then refuses the earlier results as another backend's).
    fn name(&self) -> String {
        match &self.calibration {
            Some(c) => format!(
                "gpu: {} [cost model: calibration {}, sha256 {}]",
                self.ctx.adapter,
                c.path.display(),
                c.sha256.chars().take(12).collect::<String>()
            ),
            None if self.cost != STATED_COST => {
                format!("gpu: {} [cost model: set by the caller]", self.ctx.adapter)
            }
            None => format!("gpu: {}", self.ctx.adapter),
        }
    }

    fn transform_f32(
        &mut self,
        plan: &crate::cwt::CwtPlan,
        signals: &[f32],
        normalize: bool,
        out: &mut [f32],
    ) -> Result<()> {
        if self.fallback.is_some() {
            return self.cpu().transform_f32(plan, signals, normalize, out);
        }
        let kernels = self.kernels_for_plan(plan)?;
        self.transform_kernels_f32(&kernels, plan.len(), signals, normalize, out)
    }

    /// On the device: every pair is transformed and reduced there
    /// ([`GpuBackend::diff_reduce_signals`], references expanded pairwise);
    /// whole ΔW maps come back only for the pairs that keep them, and the
    /// band peak's row of the others is recomputed on the host from the
    /// kernels' mirror (one row per signal), so `maps = false` reads back
    /// peaks alone. Coefficient maps, when kept, are transformed again for
    /// those pairs. After a device loss the whole call runs on the CPU backend.
    fn diff_maps_f32(
        &mut self,
        plan: &crate::cwt::CwtPlan,
        req: &maps::DiffRequest,
    ) -> Result<Vec<maps::DiffMap>> {
        let (n, ns) = (plan.len(), plan.num_scales());
        let (_, m) = req.check(n, ns)?;
        if self.fallback.is_some() {
            return self.cpu().diff_maps_f32(plan, req);
        }
        let kernels = self.kernels_for_plan(plan)?;
        let shape = MapShape { n_scales: ns, n };
        let len = shape.len();
        // Without coefficient maps, ΔW is the transform of the difference
        // signal (one transform per pair), against a zero reference.
        let by_difference = !req.keep.iter().any(|k| k.coefficients);
        let differences = if by_difference {
            Some(maps::difference_signals(req, n)?)
        } else {
            None
        };
        let zero = vec![0.0f32; n];
        let mut out: Vec<Option<maps::DiffMap>> = vec![None; m];
        for keep_diff in [false, true] {
            let idx: Vec<usize> = (0..m).filter(|&i| req.keep[i].diff == keep_diff).collect();
            if idx.is_empty() {
                continue;
            }
            let mut refs = Vec::with_capacity(idx.len() * n);
            let mut oth = Vec::with_capacity(idx.len() * n);
            for &i in &idx {
                match &differences {
                    Some(d) => oth.extend_from_slice(&d[i * n..(i + 1) * n]),
                    None => {
                        let r = req.reference_of[i];
                        refs.extend_from_slice(&req.references[r * n..(r + 1) * n]);
                        oth.extend_from_slice(&req.others[i * n..(i + 1) * n]);
                    }
                }
            }
            if by_difference {
                refs.extend_from_slice(&zero);
            }
            let normalize = req.normalize && !by_difference;
            let mut maps_out = keep_diff.then(|| vec![0.0f32; idx.len() * len]);
            let reds = self.diff_reduce_signals(
                &kernels,
                n,
                &refs,
                &oth,
                normalize,
                req.band.clone(),
                maps_out.as_deref_mut(),
            )?;
            let rows: Vec<usize> = reds.iter().map(|r| r.band_peak.scale_index).collect();
            let band_rows: Vec<Vec<f32>> = match &maps_out {
                Some(all) => rows
                    .iter()
                    .enumerate()
                    .map(|(k, &row)| all[k * len + row * n..k * len + (row + 1) * n].to_vec())
                    .collect(),
                None => {
                    let prep = |x: &[f32]| -> Result<Vec<Vec<f64>>> {
                        (0..x.len() / n)
                            .map(|i| prepare_signal(i, &x[i * n..(i + 1) * n], normalize))
                            .collect()
                    };
                    let r = if by_difference {
                        None
                    } else {
                        Some(prep(&refs)?)
                    };
                    Self::mirror_diff_rows(&kernels, r.as_deref(), &prep(&oth)?, &rows, n)
                }
            };
            for (k, ((&i, red), band_row)) in idx.iter().zip(reds).zip(band_rows).enumerate() {
                let coefficients = if req.keep[i].coefficients {
                    let mut w = vec![0.0f32; 2 * len];
                    let pair: Vec<f32> = refs[k * n..(k + 1) * n]
                        .iter()
                        .chain(&oth[k * n..(k + 1) * n])
                        .copied()
                        .collect();
                    self.transform_f32(plan, &pair, req.normalize, &mut w)?;
                    let wo = w.split_off(len);
                    Some((w, wo))
                } else {
                    None
                };
                out[i] = Some(maps::DiffMap {
                    reductions: red,
                    band_row,
                    diff: maps_out
                        .as_ref()
                        .map(|a| a[k * len..(k + 1) * len].to_vec()),
                    coefficients,
                });
            }
        }
        Ok(out
            .into_iter()
            .map(|d| d.expect("every pair reduced"))
            .collect())
    }

    fn bytes_read_back(&self) -> u64 {
        self.bytes_read
    }

    fn adapter(&self) -> String {
        self.ctx.adapter.to_string()
    }

    fn fell_back(&self) -> Option<String> {
        self.fallback.clone()
    }

    fn set_gpu_calibration(&mut self, cal: Calibration) -> Result<()> {
        self.set_calibration(Some(cal))
    }

    fn gpu_cost_model(&self) -> Option<serde_json::Value> {
        Some(self.cost_record())
    }

    /// WGSL has no portable f64: double precision runs on the CPU backend.
    fn transform_f64(
        &mut self,
        plan: &crate::cwt::CwtPlan,
        signals: &[f64],
        normalize: bool,
        out: &mut [f64],
    ) -> Result<()> {
        eprintln!("note: the GPU computes in f32; this f64 transform runs on the CPU");
        crate::cwt::CpuBackend::new().transform_f64(plan, signals, normalize, out)
    }
}
