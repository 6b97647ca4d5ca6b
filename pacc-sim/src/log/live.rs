//! Live view: the run log's channels served over Foxglove's WebSocket protocol while the run
//! goes, through the official `foxglove` SDK's server, bound to the loopback address only.
//!
//! The same encoded bytes go to the file and to the server ([`super::RunLogger`] encodes each
//! message once). The server advertises the [`Capability::Time`] capability and broadcasts the
//! simulation time, so Foxglove's clock follows the run. `/robot` (sent once in a file) is sent
//! again whenever a client subscribes to it, so a client that connects late still sees the
//! robot. [`Pacer`] slows the episode down to real time (or a multiple of it).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use foxglove::websocket::{Capability, ChannelView, Client, ServerListener};
use foxglove::{ChannelBuilder, Context, PartialMetadata, RawChannel, WebSocketServerHandle};

use super::channel::Topic;
use super::error::LogError;
use super::schema::channel_schema;

/// The only address the live view listens on.
pub const LIVE_HOST: &str = "127.0.0.1";

/// Where and how fast the live view runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiveOptions {
    /// TCP port on 127.0.0.1; 0 lets the system pick a free one ([`LiveServer::port`]).
    pub port: u16,
    /// Simulated seconds per wall-clock second (1 = real time), in (0, 100].
    pub realtime_factor: f64,
}

impl Default for LiveOptions {
    fn default() -> Self {
        Self {
            port: 8765,
            realtime_factor: 1.0,
        }
    }
}

impl LiveOptions {
    /// Check the real-time factor's range.
    ///
    /// ```
    /// use pacc_sim::log::LiveOptions;
    /// assert!(LiveOptions::default().validate().is_ok());
    /// let bad = LiveOptions { realtime_factor: 0.0, ..LiveOptions::default() };
    /// assert!(bad.validate().unwrap_err().to_string().contains("realtime_factor"));
    /// ```
    pub fn validate(&self) -> Result<(), LogError> {
        let f = self.realtime_factor;
        if !(f.is_finite() && f > 0.0 && f <= 100.0) {
            return Err(LogError::InvalidOption {
                field: "realtime_factor",
                value: f.to_string(),
                allowed: "a number in (0, 100]",
            });
        }
        Ok(())
    }
}

/// Sets a flag when a client subscribes to `/robot`.
struct RobotSubscriptions(Arc<AtomicBool>);

impl ServerListener for RobotSubscriptions {
    fn on_subscribe(&self, _client: Client, channel: ChannelView) {
        if channel.topic() == Topic::Robot.name() {
            self.0.store(true, Ordering::Release);
        }
    }
}

/// A running live-view server with one channel per [`Topic`].
pub struct LiveServer {
    // Keeps the channels attached to the server.
    _context: Arc<Context>,
    server: Option<WebSocketServerHandle>,
    channels: Vec<Arc<RawChannel>>,
    robot_wanted: Arc<AtomicBool>,
    port: u16,
}

impl std::fmt::Debug for LiveServer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveServer")
            .field("port", &self.port)
            .finish_non_exhaustive()
    }
}

impl LiveServer {
    /// Start the server on 127.0.0.1 and advertise every channel.
    pub fn start(options: &LiveOptions) -> Result<Self, LogError> {
        options.validate()?;
        let context = Context::new();
        let live_error = |source: foxglove::FoxgloveError| LogError::Live {
            host: LIVE_HOST,
            port: options.port,
            message: source.to_string(),
        };
        let channels = Topic::ALL
            .iter()
            .map(|topic| {
                ChannelBuilder::new(topic.name())
                    .context(&context)
                    .message_encoding(topic.encoding().message_encoding())
                    .schema(channel_schema(*topic))
                    .build_raw()
            })
            .collect::<Result<Vec<_>, _>>()
            .map_err(live_error)?;
        let robot_wanted = Arc::new(AtomicBool::new(false));
        let server = context
            .websocket_server()
            .name(env!("CARGO_PKG_NAME"))
            .bind(LIVE_HOST, options.port)
            .capabilities([Capability::Time])
            .listener(Arc::new(RobotSubscriptions(Arc::clone(&robot_wanted))))
            .start_blocking()
            .map_err(live_error)?;
        let port = server.port();
        Ok(Self {
            _context: context,
            server: Some(server),
            channels,
            robot_wanted,
            port,
        })
    }

    /// The port the server listens on.
    pub fn port(&self) -> u16 {
        self.port
    }

    /// The address a Foxglove client connects to.
    pub fn url(&self) -> String {
        format!("ws://{LIVE_HOST}:{}", self.port)
    }

    /// Send one encoded message to the subscribed clients.
    pub fn send(&self, topic: Topic, log_time_ns: u64, message: &[u8]) {
        self.channels[topic.index()]
            .log_with_meta(message, PartialMetadata::with_log_time(log_time_ns));
    }

    /// Move the clients' clock to `time_ns`.
    pub fn set_time(&self, time_ns: u64) {
        if let Some(server) = &self.server {
            server.broadcast_time(time_ns);
        }
    }

    /// Whether a client subscribed to `/robot` since the last call.
    pub fn take_robot_request(&self) -> bool {
        self.robot_wanted.swap(false, Ordering::AcqRel)
    }

    /// Number of connected clients.
    pub fn client_count(&self) -> usize {
        self.server.as_ref().map_or(0, |s| s.client_count())
    }
}

impl Drop for LiveServer {
    fn drop(&mut self) {
        if let Some(server) = self.server.take() {
            // Let the clients' sockets close in the background.
            server.stop().detach_all();
        }
    }
}

/// Paces a loop to real time: [`Pacer::wait_for`] sleeps until the wall clock catches up with
/// the simulated time divided by the factor.
#[derive(Debug, Clone, Copy)]
pub struct Pacer {
    start: Instant,
    start_sim_s: Option<f64>,
    realtime_factor: f64,
}

impl Pacer {
    /// A pacer running `realtime_factor` simulated seconds per wall-clock second.
    pub fn new(realtime_factor: f64) -> Self {
        Self {
            start: Instant::now(),
            start_sim_s: None,
            realtime_factor,
        }
    }

    /// Sleep until `sim_time_s` (counted from the first call) is due on the wall clock.
    ///
    /// ```
    /// use pacc_sim::log::Pacer;
    /// let mut pacer = Pacer::new(10.0);
    /// let start = std::time::Instant::now();
    /// pacer.wait_for(0.0);
    /// pacer.wait_for(0.5); // 0.5 s simulated at 10x: 50 ms
    /// assert!(start.elapsed().as_secs_f64() >= 0.05);
    /// ```
    pub fn wait_for(&mut self, sim_time_s: f64) {
        let t0 = *self.start_sim_s.get_or_insert_with(|| {
            self.start = Instant::now();
            sim_time_s
        });
        let due_s = (sim_time_s - t0) / self.realtime_factor;
        if !(due_s.is_finite() && due_s > 0.0) {
            return;
        }
        let ahead = Duration::from_secs_f64(due_s).saturating_sub(self.start.elapsed());
        if !ahead.is_zero() {
            std::thread::sleep(ahead);
        }
    }
}
