//! Headless device set-up: one adapter, its device and queue.

use std::fmt;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Arc, Mutex};

/// What the GPU path can fail with.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    /// No adapter matched; the message says what to install.
    #[error(
        "no GPU adapter found ({0}): install Mesa's software Vulkan \
         (`apt-get install mesa-vulkan-drivers libvulkan1`) and set \
         VK_DRIVER_FILES=/usr/share/vulkan/icd.d/lvp_icd.x86_64.json, WGPU_BACKEND=vulkan"
    )]
    NoAdapter(String),
    /// The adapter refused to create a device.
    #[error("the GPU adapter refused a device: {0}")]
    RequestDevice(#[from] wgpu::RequestDeviceError),
    /// wgpu reported a validation or out-of-memory error.
    #[error("wgpu error during {what}: {error}")]
    Wgpu {
        /// The step that failed.
        what: &'static str,
        /// wgpu's description.
        error: String,
    },
    /// Waiting for the GPU or mapping a buffer back failed.
    #[error("reading GPU results back failed: {0}")]
    Readback(String),
    /// The method runs on the CPU only (its name is given).
    #[error(
        "method {0} runs on the CPU only (the GPU renders undeformed, naive, small-step, nlst, \
         nlst-plus and volume); use --backend cpu"
    )]
    CpuOnly(&'static str),
    /// The scene cannot be drawn: its brushes do not compile, its deformers do not build, or
    /// its hull cannot be extracted.
    #[error("the scene cannot be drawn: {0}")]
    Scene(#[from] sinew_core::trace::method::RenderError),
    /// The frame does not fit this device's limits (the message names the limit and the size).
    #[error("{0}; render smaller or use --backend cpu")]
    DeviceLimit(String),
    /// The request does not fit the program or the device (stack depth, constant count, size).
    #[error("{0}")]
    Invalid(String),
    /// The device was lost (a driver reset, a removed GPU, or `destroy`); the message is wgpu's
    /// reason. Nothing drawn on it survives: make a new context (or fall back to the CPU).
    #[error("the GPU device was lost ({0}); restart the renderer or use --backend cpu")]
    DeviceLost(String),
    /// The device ran out of memory during a step.
    #[error(
        "the GPU ran out of memory during {what}: {error}; render smaller or use --backend cpu"
    )]
    OutOfMemory {
        /// The step.
        what: &'static str,
        /// wgpu's message.
        error: String,
    },
}

impl GpuError {
    /// Whether this is a fault of the device rather than of the scene or the request (a lost
    /// device, memory, a failed readback, a device limit): the same frame may still render on
    /// the CPU.
    pub fn is_device_fault(&self) -> bool {
        matches!(
            self,
            Self::DeviceLost(_)
                | Self::OutOfMemory { .. }
                | Self::Readback(_)
                | Self::DeviceLimit(_)
        )
    }
}

/// A wgpu device and queue on the adapter the environment asks for.
///
/// `WGPU_BACKEND` (e.g. `vulkan`, `gl`) picks the backends and `WGPU_ADAPTER_NAME` the adapter, via
/// wgpu's own environment helpers. The device gets the adapter's own limits (lavapipe allows 32
/// storage buffers per stage where wgpu's defaults allow 8).
pub struct GpuContext {
    adapter: wgpu::Adapter,
    /// The device kernels are created on.
    pub device: wgpu::Device,
    /// The queue commands are submitted to.
    pub queue: wgpu::Queue,
    /// Pipelines created on `device` through [`GpuContext::pipeline_created`].
    pipelines_built: AtomicU32,
    /// Why the device was lost, once wgpu has said so.
    lost: Arc<Mutex<Option<String>>>,
}

impl fmt::Debug for GpuContext {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("GpuContext")
            .field("adapter", &self.adapter_name())
            .finish_non_exhaustive()
    }
}

impl GpuContext {
    /// Opens the adapter the environment asks for (blocking).
    ///
    /// Fails with [`GpuError::NoAdapter`], whose message says what to install, when there is none.
    pub fn new() -> Result<Self, GpuError> {
        pollster::block_on(Self::new_async())
    }

    /// [`GpuContext::new`] as a future.
    ///
    /// Without `WGPU_BACKEND`, Vulkan, Metal and DX12 are tried first and GL only where none of
    /// them has an adapter: a headless machine with Vulkan then never probes EGL's displays
    /// (each probe prints a warning where `XDG_RUNTIME_DIR` is unset).
    pub async fn new_async() -> Result<Self, GpuError> {
        let from_env = wgpu::InstanceDescriptor::new_without_display_handle_from_env;
        if std::env::var_os("WGPU_BACKEND").is_some() {
            return Self::open(from_env()).await;
        }
        let mut primary = from_env();
        primary.backends = wgpu::Backends::PRIMARY;
        match Self::open(primary).await {
            Err(GpuError::NoAdapter(_)) => Self::open(from_env()).await,
            opened => opened,
        }
    }

    /// Opens an adapter of `backends` only (e.g. `wgpu::Backends::GL`), whatever `WGPU_BACKEND`
    /// says (blocking).
    pub fn with_backends(backends: wgpu::Backends) -> Result<Self, GpuError> {
        let mut descriptor = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        descriptor.backends = backends;
        pollster::block_on(Self::open(descriptor))
    }

    /// A context on a device an application already holds (an eframe window's, from
    /// `egui_wgpu::RenderState`): the renderer then draws on the window's own device and queue.
    ///
    /// The context installs the device's lost callback (replacing any earlier one), so that
    /// every later frame fails with [`GpuError::DeviceLost`].
    pub fn from_parts(adapter: wgpu::Adapter, device: wgpu::Device, queue: wgpu::Queue) -> Self {
        let lost = Arc::new(Mutex::new(None));
        let record = Arc::clone(&lost);
        device.set_device_lost_callback(move |reason, message| {
            let why = format!("{reason:?}: {message}");
            *record.lock().unwrap_or_else(|e| e.into_inner()) = Some(why);
        });
        Self {
            adapter,
            device,
            queue,
            pipelines_built: AtomicU32::new(0),
            lost,
        }
    }

    /// `Err(GpuError::DeviceLost)` once the device is lost, with wgpu's reason.
    pub fn check_alive(&self) -> Result<(), GpuError> {
        // Lets wgpu run callbacks it has queued, the lost callback among them.
        let _ = self.device.poll(wgpu::PollType::Poll);
        match self.lost.lock().unwrap_or_else(|e| e.into_inner()).clone() {
            Some(why) => Err(GpuError::DeviceLost(why)),
            None => Ok(()),
        }
    }

    /// The backend the adapter runs on (Vulkan, Metal, DX12 or GL).
    pub fn backend(&self) -> wgpu::Backend {
        self.adapter.get_info().backend
    }

    async fn open(descriptor: wgpu::InstanceDescriptor) -> Result<Self, GpuError> {
        let instance = wgpu::Instance::new(descriptor);
        let adapter = wgpu::util::initialize_adapter_from_env_or_default(&instance, None)
            .await
            .map_err(|e| GpuError::NoAdapter(e.to_string()))?;
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("sinew"),
                required_features: wgpu::Features::empty(),
                required_limits: adapter.limits(),
                ..Default::default()
            })
            .await?;
        Ok(Self::from_parts(adapter, device, queue))
    }

    /// The adapter's name, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)".
    pub fn adapter_name(&self) -> String {
        self.adapter.get_info().name
    }

    /// Whether the adapter is a software rasterizer running on the CPU (lavapipe's llvmpipe).
    pub fn is_software(&self) -> bool {
        self.adapter.get_info().device_type == wgpu::DeviceType::Cpu
    }

    /// The adapter wgpu picked.
    pub fn adapter(&self) -> &wgpu::Adapter {
        &self.adapter
    }

    /// How many compute and render pipelines sinew has created on this context's device. Every
    /// pipeline the crate builds is counted where it is created, so a test can tell whether a
    /// frame rebuilt one.
    pub fn pipelines_built(&self) -> u32 {
        self.pipelines_built.load(Ordering::Relaxed)
    }

    /// Counts one pipeline creation and passes `pipeline` through; wrap every
    /// `create_*_pipeline` call in it.
    pub(crate) fn pipeline_created<P>(&self, pipeline: P) -> P {
        self.pipelines_built.fetch_add(1, Ordering::Relaxed);
        pipeline
    }

    /// Runs `f` inside a validation error scope and turns a wgpu error into [`GpuError::Wgpu`].
    pub(crate) fn checked<T>(
        &self,
        what: &'static str,
        f: impl FnOnce() -> T,
    ) -> Result<T, GpuError> {
        let memory = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let value = f();
        let validation = pollster::block_on(scope.pop());
        let out_of_memory = pollster::block_on(memory.pop());
        if let Some(error) = out_of_memory {
            return Err(GpuError::OutOfMemory {
                what,
                error: error.to_string(),
            });
        }
        match validation {
            None => Ok(value),
            Some(error) => Err(GpuError::Wgpu {
                what,
                error: error.to_string(),
            }),
        }
    }
}
