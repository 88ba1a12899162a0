//! The host every node of this program runs on: one DDS participant (one ros2-client
//! [`Context`]) for the whole process, the watch on its threads, shutdown, and the process's
//! figures. What runs on it are [`Part`]s: the simulation node (one patient or a ward of them),
//! the HRV node, a replay. Each part creates its ROS nodes on [`Host::context`], starts its
//! work on a thread or task of its own, and gives the host a way to stop it and a channel its
//! report comes back on; [`Host::serve`] runs them all until a shutdown, until the
//! participant goes deaf, or until one part ends by itself, then stops the others and collects
//! every report. This is mini-redis's `server::run(listener, shutdown)` for DDS: the shell
//! exists once, the parts are the handlers.
//!
//! The host also owns the process's live view when one is asked for ([`crate::live_view`]):
//! one Foxglove WebSocket server per process, bound before the participant exists (so a port
//! that is taken stops start-up before anything runs), fed beside the recorder
//! ([`Host::beside_live_view`]), and stopped after the parts.

use std::future::Future;
use std::time::Instant;

use futures::stream::{FuturesUnordered, StreamExt};
use futures::FutureExt;
use ros2_client::{Context, Node, NodeName, NodeOptions};
use tokio::sync::oneshot;

use crate::live_view::{LiveView, LiveViewBind, LiveViewError, LiveViewSink};
use crate::ports::{MessageSink, Tee};

use super::dds_threads::{self, DdsThreads, DdsThreadsDied};
use super::network::{self, NetworkChoice, NetworkError};
use super::stats::cpu_seconds;

/// ros2-client (or the operating system) refused to create something a part needs.
#[derive(Debug, thiserror::Error)]
#[error("cannot create {what}")]
pub struct CreateError {
    /// Which entity (a node, topic, publisher, service, thread).
    pub what: String,
    /// ros2-client's or the operating system's error.
    #[source]
    pub source: Box<dyn std::error::Error + Send + Sync>,
}

/// `CreateError` for `what`, keeping the cause as its source (for `map_err`).
pub fn create_err<E>(what: &str) -> impl FnOnce(E) -> CreateError + '_
where
    E: std::error::Error + Send + Sync + 'static,
{
    move |e| CreateError {
        what: what.to_string(),
        source: Box::new(e),
    }
}

/// Why the host could not start.
#[derive(Debug, thiserror::Error)]
pub enum HostError {
    /// The environment or the participant (ports taken, no loopback, a bad `ROS_DOMAIN_ID`).
    #[error(transparent)]
    Network(#[from] NetworkError),
    /// The live view could not be served (the port is taken, the address is not this
    /// machine's). Nothing was started.
    #[error(transparent)]
    LiveView(#[from] LiveViewError),
}

/// One thing the host runs: a way to ask it to finish, and the channel its report comes on.
pub struct Part<R> {
    /// For the log.
    name: String,
    stop: Box<dyn FnOnce() + Send>,
    done: oneshot::Receiver<R>,
}

impl<R: Send + 'static> Part<R> {
    /// A part whose work runs on a thread of its own; `stop` asks that work to return (it must
    /// return soon after), and what it returns is the report. A panic in `work` is a part that
    /// ended without a report.
    pub fn thread(
        name: &str,
        stop: impl FnOnce() + Send + 'static,
        work: impl FnOnce() -> R + Send + 'static,
    ) -> Result<Part<R>, CreateError> {
        let (done_tx, done) = oneshot::channel();
        std::thread::Builder::new()
            .name(name.into())
            .spawn(move || {
                let _ = done_tx.send(work());
            })
            .map_err(create_err(name))?;
        Ok(Part {
            name: name.into(),
            stop: Box::new(stop),
            done,
        })
    }

    /// A part whose work is a tokio task: `work` gets the future that resolves when the part is
    /// asked to stop. Must be called inside a tokio runtime.
    pub fn task<F>(name: &str, work: impl FnOnce(oneshot::Receiver<()>) -> F) -> Part<R>
    where
        F: Future<Output = R> + Send + 'static,
    {
        let (stop_tx, stop_rx) = oneshot::channel::<()>();
        let (done_tx, done) = oneshot::channel();
        let future = work(stop_rx);
        tokio::spawn(async move {
            let _ = done_tx.send(future.await);
        });
        Part {
            name: name.into(),
            stop: Box::new(move || {
                let _ = stop_tx.send(());
            }),
            done,
        }
    }

    /// A part from its parts: `stop` asks it to finish, `done` brings its report.
    pub fn new(
        name: &str,
        stop: impl FnOnce() + Send + 'static,
        done: oneshot::Receiver<R>,
    ) -> Self {
        Part {
            name: name.into(),
            stop: Box::new(stop),
            done,
        }
    }
}

/// Why [`Host::serve`] stopped the parts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Ending {
    /// The shutdown future resolved (a signal, `--duration-s`).
    Shutdown,
    /// This part (by index) ended by itself: the others were stopped with it.
    PartEnded(usize),
    /// The participant's threads ended: nothing could be published or discovered any more.
    Deaf(DdsThreadsDied),
}

/// What a host run gives back.
#[derive(Debug)]
pub struct Served<R> {
    /// Each part's report, in the order given; `None` for a part that ended without one (its
    /// thread panicked; the panic message is on stderr).
    pub reports: Vec<Option<R>>,
    /// Why the run ended.
    pub ending: Ending,
    /// Wall time from the host's start to the last report, s.
    pub wall_s: f64,
    /// CPU time of the whole process over the same span, s (`None` where unavailable).
    pub process_cpu_s: Option<f64>,
}

/// The process's DDS participant and what watches it.
pub struct Host {
    context: Context,
    threads: DdsThreads,
    network: NetworkChoice,
    /// The Foxglove WebSocket server, when `live_view` was given to [`Host::start`].
    live_view: Option<LiveView>,
    started: Instant,
    cpu_start: Option<f64>,
}

/// What the live view's server calls itself to a viewer.
const LIVE_VIEW_NAME: &str = "sh_cardio";

impl Host {
    /// Serves the live view on `live_view`, if given, then builds the participant for
    /// `network` (see [`network::build_watched_context`]). Must be called inside a tokio
    /// runtime.
    pub async fn start(
        network: NetworkChoice,
        live_view: Option<LiveViewBind>,
    ) -> Result<Host, HostError> {
        let cpu_start = cpu_seconds();
        let live_view = match live_view {
            Some(bind) => {
                let view = LiveView::start(bind, LIVE_VIEW_NAME).await?;
                log::info!(
                    "live view: Foxglove WebSocket server on {} (subprotocols {}); open it in \
                     Foxglove or Lichtblick, layout config/foxglove/sh_cardio_layout.json",
                    view.url(),
                    crate::live_view::SUBPROTOCOLS.join(", ")
                );
                Some(view)
            }
            None => None,
        };
        let (context, threads) = network::build_watched_context(&network)?;
        Ok(Host {
            context,
            threads,
            network,
            live_view,
            started: Instant::now(),
            cpu_start,
        })
    }

    /// The live view, if this host serves one.
    pub fn live_view(&self) -> Option<&LiveView> {
        self.live_view.as_ref()
    }

    /// `recorder` with the live view beside it, when the host serves one: every message the
    /// part publishes then also goes to the viewers (see [`Tee`]). Without a live view,
    /// `recorder` itself.
    pub fn beside_live_view(
        &self,
        recorder: Option<Box<dyn MessageSink>>,
    ) -> Option<Box<dyn MessageSink>> {
        let Some(view) = &self.live_view else {
            return recorder;
        };
        let viewer: Box<dyn MessageSink> = Box::new(LiveViewSink::new(view));
        Some(match recorder {
            Some(recorder) => Box::new(Tee::new(recorder, viewer)),
            None => viewer,
        })
    }

    /// The participant's ros2-client context (nodes of every part live on it).
    pub fn context(&self) -> &Context {
        &self.context
    }

    /// Where the participant's traffic goes, and why.
    pub fn network(&self) -> &NetworkChoice {
        &self.network
    }

    /// A new ROS node on the participant. Start its spinner with [`Host::spin`] once its
    /// entities exist.
    pub fn new_node(&self, name: NodeName, options: NodeOptions) -> Result<Node, CreateError> {
        self.context
            .new_node(name, options)
            .map_err(create_err("the ROS 2 node"))
    }

    /// Starts `node`'s spinner (discovery events, parameter services, `/rosout`) on a tokio
    /// task. Must be called inside a tokio runtime.
    pub fn spin(&self, node: &mut Node) -> Result<(), CreateError> {
        let spinner = node.spinner().map_err(create_err("the node spinner"))?;
        let name = node.fully_qualified_name();
        tokio::spawn(async move {
            if let Err(e) = spinner.spin().await {
                log::error!("{name}: ROS 2 spinner stopped: {e:?}");
            }
        });
        Ok(())
    }

    /// Runs `parts` until `shutdown` resolves, the participant goes deaf, or a part ends by
    /// itself; then stops every part and waits for all reports.
    pub async fn serve<R: Send + 'static>(
        self,
        parts: Vec<Part<R>>,
        shutdown: impl Future<Output = ()>,
    ) -> Served<R> {
        let mut reports: Vec<Option<R>> = parts.iter().map(|_| None).collect();
        let mut stops = Vec::with_capacity(parts.len());
        let mut pending = FuturesUnordered::new();
        for (index, part) in parts.into_iter().enumerate() {
            stops.push((part.name, part.stop));
            pending.push(part.done.map(move |report| (index, report.ok())));
        }
        let shutdown = shutdown.fuse();
        futures::pin_mut!(shutdown);
        let watch = dds_threads::watch(self.threads, dds_threads::WATCH_PERIOD).fuse();
        futures::pin_mut!(watch);
        let ending = tokio::select! {
            _ = &mut shutdown => Ending::Shutdown,
            died = &mut watch => {
                log::error!("{died}");
                Ending::Deaf(died)
            }
            Some((index, report)) = pending.next() => {
                reports[index] = report;
                Ending::PartEnded(index)
            }
        };
        for (name, stop) in stops {
            log::debug!("stopping {name}");
            stop();
        }
        while let Some((index, report)) = pending.next().await {
            reports[index] = report;
        }
        if let Some(view) = self.live_view {
            view.stop().await;
        }
        Served {
            reports,
            ending,
            wall_s: self.started.elapsed().as_secs_f64(),
            process_cpu_s: self.cpu_start.zip(cpu_seconds()).map(|(a, b)| b - a),
        }
    }
}
