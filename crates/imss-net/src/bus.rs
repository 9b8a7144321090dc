//! The transport under the nodes: publish bytes on a key, receive what one's subscriptions
//! match. [`ZenohBus`] is an Eclipse Zenoh session (peer or client mode, multicast scouting
//! off, the endpoints it is given: TCP on loopback, mutual TLS with the room's access control
//! beyond it, see [`crate::security`]); [`MemoryBus`] is an in-process stand-in for tests of the
//! node logic.

use std::net::IpAddr;
use std::path::PathBuf;
use std::sync::mpsc::{Receiver, Sender, channel};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use zenoh::Wait;
use zenoh::qos::CongestionControl;

use imss_core::{Checked, Validate};
use serde_json::Value;

use crate::error::{Error, Result};
use crate::security::{Policy, TlsFiles};

/// How long a client session waits for its router when it opens (ms).
const CLIENT_WAIT_MS: u64 = 20_000;

/// A publish/subscribe transport.
pub trait Bus {
    /// Publishes `payload` on `key`.
    ///
    /// # Errors
    /// A transport failure.
    fn publish(&self, key: &str, payload: Vec<u8>) -> Result<()>;

    /// Publishes `payload` on `key`, dropped rather than held where a link on its way is
    /// congested or down: for what goes beyond the room (tracks to a building's viewers,
    /// heartbeats), so that a slow or cut link to another floor cannot hold up the routers
    /// that also carry the room's own sensor messages. The same as [`Bus::publish`] unless
    /// the transport can drop.
    ///
    /// # Errors
    /// A transport failure.
    fn publish_droppable(&self, key: &str, payload: Vec<u8>) -> Result<()> {
        self.publish(key, payload)
    }

    /// The next message matching this bus's subscriptions, waiting at most `timeout`.
    ///
    /// # Errors
    /// A transport failure.
    fn recv(&self, timeout: Duration) -> Result<Option<(String, Vec<u8>)>>;
}

/// How the fusion node publishes what leaves the room (tracks and heartbeats).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Delivery {
    /// Dropped where a link on the way is congested or down ([`Bus::publish_droppable`]): a
    /// slow or cut link to another floor cannot hold up the room.
    #[default]
    Droppable,
    /// Held until the link takes it ([`Bus::publish`]): nothing lost to congestion, at the
    /// price that a stalled link towards a viewer stalls the routers on the way, and with
    /// them the room's own sensor messages (the negative control of the building claims).
    Blocking,
}

impl Delivery {
    /// Publishes `payload` on `key` over `bus` this way.
    ///
    /// # Errors
    /// A transport failure.
    pub fn publish<B: Bus + ?Sized>(self, bus: &B, key: &str, payload: Vec<u8>) -> Result<()> {
        match self {
            Self::Droppable => bus.publish_droppable(key, payload),
            Self::Blocking => bus.publish(key, payload),
        }
    }
}

/// How a Zenoh session takes part in the network.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SessionMode {
    /// A peer: connects to its endpoints and accepts connections on its own.
    #[default]
    Peer,
    /// A client: reaches the network through the router or peer it connects to.
    Client,
    /// A router: routes between the peers, clients and routers connected to it (a floor's
    /// router, see `docs/scaling.md`).
    Router,
}

impl SessionMode {
    fn name(self) -> &'static str {
        match self {
            Self::Peer => "peer",
            Self::Client => "client",
            Self::Router => "router",
        }
    }
}

/// How a node opens its Zenoh session (checked by [`BusParams::check`]).
///
/// The endpoints are Zenoh's: `tcp/127.0.0.1:17447`, `quic/fusion.floor-1:17447`,
/// `tls/[fd00::5]:7447`. A session whose endpoints are all on loopback may run over plain TCP;
/// one that listens or connects beyond loopback needs [`BusParams::tls`] and
/// [`BusParams::access`], or [`BusParams::insecure`].
///
/// **QUIC or TLS over TCP.** Both are mutual TLS (rustls) with the same certificates and the
/// same access control. [`BusParams::secured`] picks `quic/`: Zenoh 1.10's `tls/` link reads
/// and writes one rustls session from two tasks at once (eclipse-zenoh/zenoh#2557), and on a
/// loaded machine this now and then tears the link down (`TX task failed: handshake not
/// complete`), losing the messages in flight until the client dials again (measured in
/// `docs/security.md`: a burst of 7 to 15 frames in 2 runs of 10 over `tls/`, none over
/// `quic/` or `tcp/`). `tls/` stays available for networks that pass only TCP.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BusParams {
    /// Endpoints to listen on.
    pub listen: Vec<String>,
    /// Endpoints to connect to.
    pub connect: Vec<String>,
    /// Peer, client or router.
    pub mode: SessionMode,
    /// Mutual TLS: this node's certificate and key and the building's CA. With it, every
    /// endpoint must be `quic/…` or `tls/…`, and peers without a certificate of the CA are
    /// refused.
    pub tls: Option<TlsFiles>,
    /// The room's access control (default deny), applied to what peers send this node and
    /// what it sends them; it replaces the configuration file's `access_control`, if any.
    pub access: Option<Policy>,
    /// A Zenoh configuration file (JSON5, Zenoh's documented format) to start from; the
    /// settings above are applied over it.
    pub zenoh_config: Option<PathBuf>,
    /// Gossip scouting: peers learn of each other through the peers they reach (off by
    /// default: a node talks only to its endpoints).
    pub gossip: bool,
    /// Run beyond loopback without TLS or access control (the operator's explicit choice).
    pub insecure: bool,
}

/// Checked session parameters (from [`BusParams::check`]); reads as [`BusParams`].
pub type BusConfig = Checked<BusParams>;

impl BusParams {
    /// A node that listens on `endpoint`.
    pub fn listening(endpoint: &str) -> Self {
        Self { listen: vec![endpoint.to_owned()], ..Self::default() }
    }

    /// A node that connects to `endpoint`.
    pub fn connecting(endpoint: &str) -> Self {
        Self { connect: vec![endpoint.to_owned()], ..Self::default() }
    }

    /// The same, secured with `tls` and `access` (with their `tcp/` endpoints turned to
    /// `quic/`: see above why not `tls/`).
    pub fn secured(self, tls: TlsFiles, access: Policy) -> Self {
        let to_tls = |v: Vec<String>| v.into_iter().map(|e| e.replacen("tcp/", "quic/", 1)).collect();
        Self {
            listen: to_tls(self.listen),
            connect: to_tls(self.connect),
            tls: Some(tls),
            access: Some(access),
            ..self
        }
    }

    /// Whether the Zenoh configuration file ([`BusParams::zenoh_config`]) enables access
    /// control of its own (a building's: [`crate::write_building_certificates`]); `false`
    /// without a file.
    ///
    /// # Errors
    /// [`Error::Config`] for a file that cannot be read.
    pub fn file_access_control(&self) -> Result<bool> {
        Ok(self.file_config()?.is_some_and(|c| access_control_on(&c)))
    }

    /// The configuration file's contents, if there is one.
    fn file_config(&self) -> Result<Option<zenoh::Config>> {
        let Some(path) = &self.zenoh_config else { return Ok(None) };
        zenoh::Config::from_file(path)
            .map(Some)
            .map_err(|e| Error::Config { field: "zenoh_config", reason: format!("{}: {e}", path.display()) })
    }

    /// Checks the parameters.
    ///
    /// # Errors
    /// [`Error::Config`] naming the field: an endpoint that is not `tcp/`, `quic/` or `tls/`
    /// with a host and port, a `tcp/` endpoint with TLS or a secure one without, TLS files that are
    /// missing, a Zenoh configuration file that cannot be read; [`Error::Insecure`] for an
    /// endpoint beyond loopback without TLS and access control (unless `insecure`).
    pub fn check(self) -> Result<BusConfig> {
        Checked::new(self)
    }

    /// The Zenoh configuration these parameters make.
    fn zenoh(&self) -> Result<zenoh::Config> {
        let mut c = self.file_config()?.unwrap_or_default();
        let mut set = vec![
            ("mode", format!("\"{}\"", self.mode.name())),
            ("scouting/multicast/enabled", "false".to_owned()),
            ("scouting/gossip/enabled", self.gossip.to_string()),
            // A lost peer (a fusion node restarted) is dialled again soon, then every quarter
            // second: the frames the sensors send until they are back with it are lost, and a
            // fall's drop is measured through a break of at most two seconds (a dial is one
            // connection attempt on the network, cheap at that rate).
            (
                "connect/retry",
                r#"{"period_init_ms": 50, "period_max_ms": 250, "period_increase_factor": 1.5}"#.to_owned(),
            ),
        ];
        if self.mode == SessionMode::Client {
            // A client has only its router: it waits for it (a router started at the same
            // time, or coming back) rather than failing at once.
            set.push(("connect/timeout_ms", CLIENT_WAIT_MS.to_string()));
        }
        if self.zenoh_config.is_none() || !self.listen.is_empty() {
            set.push(("listen/endpoints", json_list(&self.listen)));
        }
        if self.zenoh_config.is_none() || !self.connect.is_empty() {
            set.push(("connect/endpoints", json_list(&self.connect)));
        }
        if let Some(t) = &self.tls {
            let path = |p: &PathBuf| serde_json::to_string(&p.display().to_string()).unwrap_or_default();
            set.extend([
                ("transport/link/tls/root_ca_certificate", path(&t.ca)),
                ("transport/link/tls/listen_certificate", path(&t.certificate)),
                ("transport/link/tls/listen_private_key", path(&t.private_key)),
                ("transport/link/tls/connect_certificate", path(&t.certificate)),
                ("transport/link/tls/connect_private_key", path(&t.private_key)),
                ("transport/link/tls/enable_mtls", "true".to_owned()),
            ]);
        }
        if let Some(p) = &self.access {
            set.push(("access_control", p.access_control().to_string()));
        }
        for (key, value) in set {
            c.insert_json5(key, &value).map_err(transport("configure"))?;
        }
        Ok(c)
    }
}

/// Whether a Zenoh configuration enables access control.
fn access_control_on(c: &zenoh::Config) -> bool {
    c.get_json("access_control/enabled").is_ok_and(|v| v.trim() == "true")
}

/// Whether an endpoint's host is this machine's loopback; `None` when the endpoint is not
/// `proto/host:port`.
fn on_loopback(endpoint: &str) -> Option<bool> {
    let (_, address) = endpoint.split_once('/')?;
    let address = address.split('#').next()?;
    let (host, port) = address.rsplit_once(':')?;
    port.parse::<u16>().ok()?;
    let host = host.trim_start_matches('[').trim_end_matches(']');
    if host.is_empty() {
        return None;
    }
    Some(host.eq_ignore_ascii_case("localhost") || host.parse::<IpAddr>().is_ok_and(|ip| ip.is_loopback()))
}

/// Whether an endpoint runs over mutual TLS (`quic/` or `tls/`).
fn secure_scheme(endpoint: &str) -> bool {
    endpoint.starts_with("quic/") || endpoint.starts_with("tls/")
}

/// Why `endpoint` is not one.
fn not_an_endpoint(endpoint: &str) -> String {
    format!("`{endpoint}` is not `tcp/HOST:PORT`, `quic/HOST:PORT` or `tls/HOST:PORT`")
}

/// The endpoints of a Zenoh configuration at `key` for a session of `mode`, as strings.
fn endpoints_of(c: &zenoh::Config, key: &str, mode: SessionMode) -> Vec<String> {
    let Ok(text) = c.get_json(key) else { return Vec::new() };
    let strings = |v: &Vec<Value>| v.iter().filter_map(|e| e.as_str().map(str::to_owned)).collect();
    match serde_json::from_str::<Value>(&text) {
        Ok(Value::Array(v)) => strings(&v),
        // Mode-dependent endpoints: this mode's.
        Ok(Value::Object(m)) => m.get(mode.name()).and_then(Value::as_array).map(strings).unwrap_or_default(),
        _ => Vec::new(),
    }
}

impl Validate for BusParams {
    type Error = Error;
    fn validate(&self) -> Result<()> {
        // The endpoints given here, before Zenoh sees them, so that the error names the flag.
        for (field, list) in [("listen", &self.listen), ("connect", &self.connect)] {
            for e in list.iter() {
                if on_loopback(e).is_none() || !(e.starts_with("tcp/") || secure_scheme(e)) {
                    return Err(Error::Config { field, reason: not_an_endpoint(e) });
                }
            }
        }
        if let Some(t) = &self.tls {
            t.check_present()?;
        }
        // Then every endpoint the session will use, a configuration file's included.
        let c = self.zenoh()?;
        let tls_on =
            self.tls.is_some() || c.get_json("transport/link/tls/enable_mtls").is_ok_and(|v| v.trim() == "true");
        let acl_on = self.access.is_some() || access_control_on(&c);
        for (field, list) in [
            ("listen", endpoints_of(&c, "listen/endpoints", self.mode)),
            ("connect", endpoints_of(&c, "connect/endpoints", self.mode)),
        ] {
            for e in &list {
                let Some(local) = on_loopback(e) else {
                    return Err(Error::Config { field, reason: not_an_endpoint(e) });
                };
                let tls = secure_scheme(e);
                if !tls && !e.starts_with("tcp/") {
                    return Err(Error::Config {
                        field,
                        reason: format!("`{e}`: only tcp/, quic/ and tls/ endpoints are built in"),
                    });
                }
                if tls != tls_on {
                    let reason = if tls {
                        "a quic/ or tls/ endpoint without TLS files"
                    } else {
                        "a tcp/ endpoint with TLS: use quic/ (or tls/)"
                    };
                    return Err(Error::Config { field, reason: format!("`{e}`: {reason}") });
                }
                let secured = tls_on && acl_on;
                if !(local || secured || self.insecure) {
                    return Err(Error::Insecure { endpoint: e.clone() });
                }
            }
        }
        Ok(())
    }
}

/// A Zenoh session with its subscriptions.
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
    /// Endpoints Zenoh rejects, a port in use, TLS files it cannot read, invalid key
    /// expressions.
    pub fn open(config: &BusConfig, subscribe: &[String]) -> Result<Self> {
        let c = config.zenoh()?;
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

    fn publish_droppable(&self, key: &str, payload: Vec<u8>) -> Result<()> {
        self.session.put(key, payload).congestion_control(CongestionControl::Drop).wait().map_err(transport("publish"))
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
type Message = (String, Vec<u8>);

/// The endpoints of an in-process network: a key prefix and where its messages go.
type Routes = Arc<Mutex<Vec<(String, Sender<Message>)>>>;

/// An in-process bus: every message goes to every endpoint whose prefixes match.
#[derive(Clone, Default)]
pub struct MemoryBus {
    routes: Routes,
    inbox: Option<Arc<Mutex<Receiver<Message>>>>,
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
