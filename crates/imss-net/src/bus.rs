//! The transport under the nodes: publish bytes on a key, receive what one's subscriptions
//! match. [`ZenohBus`] is Eclipse Zenoh in peer mode with scouting off and explicit TCP
//! endpoints; [`MemoryBus`] is an in-process stand-in for tests of the node logic.

use std::sync::mpsc::{Receiver, Sender, channel};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use zenoh::Wait;
use zenoh::qos::CongestionControl;

use crate::error::{Error, Result};

/// A publish/subscribe transport.
pub trait Bus {
    /// Publishes `payload` on `key`.
    ///
    /// # Errors
    /// A transport failure.
    fn publish(&self, key: &str, payload: Vec<u8>) -> Result<()>;

    /// The next message matching this bus's subscriptions, waiting at most `timeout`.
    ///
    /// # Errors
    /// A transport failure.
    fn recv(&self, timeout: Duration) -> Result<Option<(String, Vec<u8>)>>;
}

/// Where a Zenoh node listens and whom it connects to.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Endpoints {
    /// Endpoints to listen on (e.g. `tcp/127.0.0.1:17447`).
    pub listen: Vec<String>,
    /// Endpoints to connect to.
    pub connect: Vec<String>,
}

/// Zenoh in peer mode: no multicast or gossip scouting, only the given endpoints.
pub struct ZenohBus {
    session: zenoh::Session,
    subscribers: Vec<zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>>,
}

/// A transport failure in `operation`.
fn transport(operation: &'static str) -> impl Fn(Box<dyn std::error::Error + Send + Sync>) -> Error {
    move |e| Error::Transport { operation, reason: e.to_string() }
}

/// A poisoned lock of the in-process bus, as a transport failure.
fn poisoned<T>(operation: &'static str) -> impl Fn(std::sync::PoisonError<T>) -> Error {
    move |e| Error::Transport { operation, reason: e.to_string() }
}

fn json_list(v: &[String]) -> String {
    serde_json::to_string(v).unwrap_or_else(|_| "[]".into())
}

impl ZenohBus {
    /// Opens a session and subscribes to `subscribe` (key expressions).
    ///
    /// # Errors
    /// Endpoints Zenoh rejects, a port in use, invalid key expressions.
    pub fn open(endpoints: &Endpoints, subscribe: &[String]) -> Result<Self> {
        let mut c = zenoh::Config::default();
        for (key, value) in [
            ("mode", "\"peer\"".to_owned()),
            ("scouting/multicast/enabled", "false".to_owned()),
            ("scouting/gossip/enabled", "false".to_owned()),
            ("listen/endpoints", json_list(&endpoints.listen)),
            ("connect/endpoints", json_list(&endpoints.connect)),
            // A lost peer (a fusion node restarted) is dialled again soon, then every second.
            (
                "connect/retry",
                r#"{"period_init_ms": 100, "period_max_ms": 1000, "period_increase_factor": 2}"#.to_owned(),
            ),
        ] {
            c.insert_json5(key, &value).map_err(transport("configure"))?;
        }
        let session = zenoh::open(c).wait().map_err(transport("open"))?;
        let subscribers = subscribe
            .iter()
            .map(|k| session.declare_subscriber(k.as_str()).wait().map_err(transport("subscribe")))
            .collect::<Result<_>>()?;
        Ok(Self { session, subscribers })
    }

    /// Closes the session (a node going away).
    ///
    /// # Errors
    /// A transport failure.
    pub fn close(self) -> Result<()> {
        self.session.close().wait().map_err(transport("close"))
    }
}

impl Bus for ZenohBus {
    fn publish(&self, key: &str, payload: Vec<u8>) -> Result<()> {
        // Block rather than drop when the link is congested: losses are the fault injector's
        // to make, not the transport's.
        self.session.put(key, payload).congestion_control(CongestionControl::Block).wait().map_err(transport("publish"))
    }

    fn recv(&self, timeout: Duration) -> Result<Option<(String, Vec<u8>)>> {
        let deadline = std::time::Instant::now() + timeout;
        loop {
            for s in &self.subscribers {
                if let Some(sample) = s.try_recv().map_err(transport("receive"))? {
                    return Ok(Some((sample.key_expr().to_string(), sample.payload().to_bytes().to_vec())));
                }
            }
            if std::time::Instant::now() >= deadline {
                return Ok(None);
            }
            std::thread::sleep(Duration::from_micros(200));
        }
    }
}

/// A message on the in-process bus: its key and payload.
type Delivery = (String, Vec<u8>);

/// The endpoints of an in-process network: a key prefix and where its messages go.
type Routes = Arc<Mutex<Vec<(String, Sender<Delivery>)>>>;

/// An in-process bus: every message goes to every endpoint whose prefixes match.
#[derive(Clone, Default)]
pub struct MemoryBus {
    routes: Routes,
    inbox: Option<Arc<Mutex<Receiver<Delivery>>>>,
}

impl MemoryBus {
    /// A new, empty network.
    pub fn network() -> Self {
        Self::default()
    }

    /// An endpoint on the same network receiving the keys that start with one of `prefixes`.
    pub fn endpoint(&self, prefixes: &[&str]) -> Self {
        let (tx, rx) = channel();
        if let Ok(mut r) = self.routes.lock() {
            r.extend(prefixes.iter().map(|p| ((*p).to_owned(), tx.clone())));
        }
        Self { routes: self.routes.clone(), inbox: Some(Arc::new(Mutex::new(rx))) }
    }
}

impl Bus for MemoryBus {
    fn publish(&self, key: &str, payload: Vec<u8>) -> Result<()> {
        let routes = self.routes.lock().map_err(poisoned("publish"))?;
        for (prefix, tx) in routes.iter() {
            if key.starts_with(prefix.as_str()) {
                // A closed endpoint is a node gone; the message is lost, as on a network.
                let _ = tx.send((key.to_owned(), payload.clone()));
            }
        }
        Ok(())
    }

    fn recv(&self, timeout: Duration) -> Result<Option<(String, Vec<u8>)>> {
        let Some(inbox) = &self.inbox else { return Ok(None) };
        let rx = inbox.lock().map_err(poisoned("receive"))?;
        Ok(rx.recv_timeout(timeout).ok())
    }
}
