//! `imss node building`: a building as separate processes, each floor a Zenoh router and each
//! room its fusion, camera and RFID nodes, joined as on real hosts: every node in a Linux
//! network namespace of its own, linked to its floor by a veth pair; the floors linked in a
//! chain; a building-level viewer in a namespace of its own, linked to floor 0. The hosts'
//! addresses (10.50.0.0/16 and 10.60.0.0/16) exist only inside the namespaces, so no traffic
//! leaves them.
//!
//! ```text
//!  viewer ── floor 0 router ── floor 1 router ── …      (the link floor 1 ↔ floor 0 is cut)
//!              │  (bridge)        │  (bridge)
//!        room f0-r0 nodes    room f1-r0 nodes
//!        room f0-r1 nodes    room f1-r1 nodes
//! ```
//!
//! The link between floor 1 and floor 0 is cut (`ip link set … down`) for `--cut-for`
//! simulated seconds at `--cut-at`, then restored. What it must cost: nothing within a room
//! (every room's fused tracks equal its in-process run), and at the viewer only the tracks of
//! the rooms beyond the cut, and only those published while the link was down (and while the
//! routers reconnect, [`RECONNECT`]).
//!
//! A stranger on the last floor watches every room: with `--secure` (every link mutual TLS
//! over QUIC, one CA for the building, every process under the union of the rooms' access
//! control, [`imss_net::Building`]) it holds room `f0-r0`'s camera 0 certificate and must
//! receive no track; over plain TCP it needs no certificate and receives them all (what
//! securing the building prevents).
//!
//! Making namespaces needs root and `ip` (iproute2). Without them the same processes run on
//! loopback, each floor's router on its own port and the link between floors a TCP relay in
//! this process ([`imss_net::relay::Relay`]) that, cut, carries nothing and closes nothing, as
//! a pulled cable; the report says which ran and why (a secured building runs only in
//! namespaces: the relays carry TCP, its links are QUIC). `imss_net::building` is the same
//! building in one process.

use std::collections::BTreeMap;
use std::io::{BufRead as _, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context as _, Result, bail};
use imss_core::stats::quantile;
use imss_system::{Dithering, Mode, Scenario, System, Track};
use serde::{Deserialize, Serialize};

pub use imss_net::building::room_names;
pub use imss_net::building::{Cut, IN_FLIGHT, RECONNECT, Received};
use imss_net::building::{touched, unseen};
use imss_net::loopback::differing;

use crate::node::Reaped;
use imss_net::relay::Relay;
use imss_net::{Delivery, FusionReport, wall_clock};

/// The first simulated seconds of a run (s), left out of the steady latency: with dozens of
/// processes or sessions starting on a few cores, a sensor that starts late catches up there.
pub const WARM_UP: f64 = 2.0;

/// The longest the viewer may take to hear every room's fusion node (wall s).
const READY_WAIT: f64 = 60.0;

/// The stranger's host, on the last floor.
const STRANGER: &str = "stranger";

/// The building's name in its certificates.
const BUILDING: &str = "building";

/// The building's viewer.
const MONITOR: &str = "monitor";

/// The Zenoh port every router listens on inside its namespace.
const ROUTER_PORT: u16 = 7447;

/// The most floors and rooms per floor of one building.
pub const MAX_FLOORS: usize = 8;
/// See [`MAX_FLOORS`].
pub const MAX_ROOMS_PER_FLOOR: usize = 16;

/// What the building is and how it is tested.
#[derive(Debug, Clone)]
pub struct Plan {
    /// Floors (a router each).
    pub floors: usize,
    /// Rooms per floor.
    pub rooms: usize,
    /// The scenario every room runs (each with its own seed: the seed plus the room's index).
    pub scenario: Scenario,
    /// Simulated seconds per wall second.
    pub pace: f64,
    /// The link between floors 1 and 0 cut at this simulated time (s) for this long (none with
    /// one floor).
    pub cut: Option<(f64, f64)>,
    /// Run on loopback even where namespaces could be made.
    pub loopback: bool,
    /// Every link mutual TLS (QUIC) with certificates of one building CA, every session under
    /// the building's access control ([`imss_net::Building`]); in namespaces only (the
    /// loopback variant's relays carry TCP).
    pub secure: bool,
    /// How the fusion nodes publish their tracks and heartbeats (`Blocking`: the defect the
    /// building found, for comparison).
    pub tracks: Delivery,
    /// The loopback port of floor 0's router (floor f's is `port + f`), in the loopback
    /// variant.
    pub port: u16,
    /// The folder for the rooms' scenarios, reports and the viewer's record.
    pub out: PathBuf,
}

/// How the building's hosts were joined.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Network {
    /// Network namespaces and veth pairs.
    Namespaces,
    /// Loopback ports, the links between floors relays in the runner's process; why.
    Loopback {
        /// Why not namespaces.
        why: String,
    },
}

/// One room's result.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RoomReport {
    /// The room's name (`f<floor>-r<room>`).
    pub room: String,
    /// Its floor.
    pub floor: usize,
    /// Frames of the run.
    pub frames: usize,
    /// Frames whose fused tracks differ from the in-process run's (must be 0).
    pub differ: usize,
    /// Frames the building's viewer received.
    pub seen: usize,
    /// Frames the viewer did not receive.
    pub unseen: usize,
    /// Of those, frames outside the cut (from [`IN_FLIGHT`] before its start to
    /// [`RECONNECT`] after its end; must be 0).
    pub unseen_outside_cut: usize,
    /// Frames the viewer received whose tracks differ from the fusion node's report.
    pub altered: usize,
    /// The fusion node's latency from a sensor's publishing to the tracks' (ms): p50, p99.
    pub fusion_ms: (f64, f64),
    /// The same from [`WARM_UP`] on (ms): p50, p99.
    pub fusion_steady_ms: (f64, f64),
    /// From the fusion node's publishing of tracks to the viewer's receipt (ms), p50 and p99,
    /// of the tracks the cut did not touch (beyond it, those published from [`IN_FLIGHT`]
    /// before it to [`RECONNECT`] after it are left out).
    pub viewer_ms: (f64, f64),
    /// The longest delivery of all (ms): the cut is felt beyond it as a delay where nothing
    /// is lost.
    pub viewer_worst_ms: f64,
}

/// What `node building` found.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BuildingReport {
    /// How the hosts were joined.
    pub network: Network,
    /// Whether every link was mutual TLS under the building's access control.
    pub secure: bool,
    /// Track messages a stranger on floor 1 (the last floor of a one-floor building) received
    /// of any room, watching them all: in a secured building a client with room `f0-r0`'s
    /// camera 0 certificate (a compromised camera of the building's own CA), which must get
    /// none; in a plain one a client with no certificate (which gets them: what securing the
    /// building prevents).
    pub stranger: usize,
    /// The link cut.
    pub cut: Option<Cut>,
    /// Per room.
    pub rooms: Vec<RoomReport>,
    /// Over every room: the fusion nodes' latency (ms), p50 and p99.
    pub fusion_ms: (f64, f64),
    /// Over every room, from [`WARM_UP`] on: the fusion nodes' latency (ms), p50 and p99.
    pub fusion_steady_ms: (f64, f64),
    /// Over every room: the viewer's latency (ms) of the tracks the cut did not touch, p50
    /// and p99.
    pub viewer_ms: (f64, f64),
}

impl BuildingReport {
    /// Every room's tracks equal its in-process run's, the viewer lost nothing outside the cut
    /// and received nothing altered; secured, the stranger received nothing.
    pub fn passed(&self) -> bool {
        self.rooms.iter().all(|r| r.differ == 0 && r.unseen_outside_cut == 0 && r.altered == 0 && r.seen > 0)
            && !(self.secure && self.stranger > 0)
    }
}

/// A room of the building.
struct Room {
    name: String,
    floor: usize,
    scenario: PathBuf,
    report: PathBuf,
    local: Vec<Vec<Track>>,
    pairs: usize,
    fps: f64,
}

/// Runs the building; the report is also written to `plan.out/building.json`.
///
/// # Errors
/// Sizes out of range; a node that fails; namespaces that cannot be set up once made.
pub fn run(plan: &Plan) -> Result<BuildingReport> {
    if plan.floors == 0 || plan.floors > MAX_FLOORS || plan.rooms == 0 || plan.rooms > MAX_ROOMS_PER_FLOOR {
        bail!(
            "--floors must be 1 to {MAX_FLOORS} and --rooms 1 to {MAX_ROOMS_PER_FLOOR} (got {} and {})",
            plan.floors,
            plan.rooms
        );
    }
    if !(plan.pace.is_finite() && plan.pace > 0.0) {
        bail!("the pace must be a finite number above 0 (got {}): the cut is timed by it", imss_core::Shown(plan.pace));
    }
    if let Some((at, gone)) = plan.cut {
        if !(at.is_finite() && at >= 0.0 && gone.is_finite() && gone > 0.0) {
            bail!(
                "the cut must start at a finite time of at least 0 and last a finite time above 0 (got {} and {})",
                imss_core::Shown(at),
                imss_core::Shown(gone)
            );
        }
    }
    if plan.port.checked_add(MAX_FLOORS as u16).is_none() {
        bail!(
            "--port {} leaves no room for the floors' routers above it: give a port below {}",
            plan.port,
            u16::MAX - MAX_FLOORS as u16
        );
    }
    std::fs::create_dir_all(&plan.out)?;
    let mut rooms = Vec::new();
    // The longest a room's simulation took here: what each sensor process does first.
    let mut startup: f64 = 0.0;
    for (i, (floor, name)) in room_names(plan.floors, plan.rooms).into_iter().enumerate() {
        let mut s = plan.scenario.clone();
        s.seed = plan.scenario.seed.wrapping_add(i as u64);
        let dir = plan.out.join(&name);
        std::fs::create_dir_all(&dir)?;
        let scenario = dir.join("scenario.json");
        std::fs::write(&scenario, serde_json::to_string_pretty(&s)?)?;
        // What a sensor process does before its first frame: make the room's system and
        // simulate it.
        let started = Instant::now();
        let system = System::new(s)?;
        let streams = system.simulate(Dithering::Off)?;
        startup = startup.max(started.elapsed().as_secs_f64());
        let local = system.track(&streams, Mode::Fused)?.tracks;
        let (pairs, fps) = (system.views().len(), system.scenario().frame_rate);
        rooms.push(Room { name, floor, scenario, report: dir.join("fusion.json"), local, pairs, fps });
    }
    let exe = std::env::current_exe()?;
    let made =
        if plan.loopback { Err(anyhow::anyhow!("asked for (--loopback)")) } else { Namespaces::make(plan, &rooms) };
    let (network, hosts) = match made {
        Ok(ns) => (Network::Namespaces, Hosts::Namespaces(ns)),
        Err(e) if plan.secure => {
            bail!(
                "a secured building runs in network namespaces (its links are QUIC, the loopback variant's relays carry TCP), and they could not be made: {e:#}"
            )
        }
        Err(e) => {
            let why = format!("{e:#}");
            println!("the building runs on loopback, not in network namespaces: {why}");
            (Network::Loopback { why }, Hosts::Loopback(Relays::open(plan)?))
        }
    };
    let record = plan.out.join("viewer.json");
    let _ = std::fs::remove_file(&record);
    let trust = if plan.secure { Some(Trust::write(plan, &rooms)?) } else { None };
    let (cut, received, stranger) = run_nodes(plan, &rooms, &hosts, &exe, &record, startup, trust.as_ref())
        .map_err(|e| anyhow::anyhow!("{e:#}\n{}", log_tails(&plan.out.join("logs"))))?;
    drop(hosts);
    let mut report = compare(&rooms, network, cut, &received)?;
    (report.secure, report.stranger) = (plan.secure, stranger);
    std::fs::write(plan.out.join("building.json"), serde_json::to_string_pretty(&report)?)?;
    Ok(report)
}

/// Where the nodes run and how the link between floors is cut.
enum Hosts {
    Namespaces(Namespaces),
    Loopback(Relays),
}

impl Hosts {
    /// The command that runs `exe` on `host`.
    fn command(&self, host: &str, exe: &Path) -> Command {
        match self {
            Self::Namespaces(ns) => {
                let mut c = Command::new("ip");
                c.args(["netns", "exec", &ns.name(host)]).arg(exe);
                c
            }
            Self::Loopback(_) => Command::new(exe),
        }
    }

    /// Floor `f`'s router: where it listens, and where its nodes connect.
    fn router(&self, f: usize) -> (String, String) {
        match self {
            Self::Namespaces(_) => {
                (format!("tcp/0.0.0.0:{ROUTER_PORT}"), format!("tcp/{}:{ROUTER_PORT}", floor_gateway(f)))
            }
            Self::Loopback(r) => {
                let e = format!("tcp/127.0.0.1:{}", r.port + f as u16);
                (e.clone(), e)
            }
        }
    }

    /// Where floor `f`'s router (f ≥ 1) dials floor `f − 1`'s; where the viewer dials floor 0's.
    fn uplink(&self, f: usize) -> String {
        match self {
            Self::Namespaces(_) => format!("tcp/{}:{ROUTER_PORT}", link_address(f, 1)),
            Self::Loopback(r) if f == 0 => format!("tcp/127.0.0.1:{}", r.port),
            Self::Loopback(r) => format!("tcp/127.0.0.1:{}", r.relays[f - 1].port()),
        }
    }

    /// Cuts (`down`) or restores the link between floor 1 and floor 0.
    fn set_link(&self, down: bool) -> Result<()> {
        match self {
            Self::Namespaces(ns) => {
                ip(&["-n", &ns.name("floor-1"), "link", "set", "up0", if down { "down" } else { "up" }])
            }
            Self::Loopback(r) => {
                r.relays[0].set_down(down);
                Ok(())
            }
        }
    }
}

/// Floor `f`'s bridge address, where its router listens for its rooms' nodes.
fn floor_gateway(f: usize) -> String {
    format!("10.50.{f}.1")
}

/// The address of end `side` (1: the lower floor's, or floor 0's towards the viewer; 2: the
/// upper floor's, or the viewer's) of link `f` (f ≥ 1: floor f to f − 1; 0: the viewer to
/// floor 0).
fn link_address(f: usize, side: u8) -> String {
    format!("10.60.{f}.{side}")
}

/// Runs `ip` with `args`; its error output when it fails.
fn ip(args: &[&str]) -> Result<()> {
    let out = Command::new("ip").args(args).output().context("running ip (iproute2)")?;
    if !out.status.success() {
        bail!("ip {}: {}", args.join(" "), String::from_utf8_lossy(&out.stderr).trim());
    }
    Ok(())
}

/// The building's namespaces, deleted (with everything in them) when dropped.
struct Namespaces {
    prefix: String,
    made: Vec<String>,
}

impl Namespaces {
    fn name(&self, host: &str) -> String {
        format!("{}-{host}", self.prefix)
    }

    fn add(&mut self, host: &str) -> Result<String> {
        let name = self.name(host);
        ip(&["netns", "add", &name])?;
        self.made.push(name.clone());
        ip(&["-n", &name, "link", "set", "lo", "up"])?;
        Ok(name)
    }

    /// A veth pair: `a_if` with `a_addr` in `a`, `b_if` in `b` with `b_addr` (or on `b`'s
    /// bridge when `None`).
    fn link(a: &str, a_if: &str, a_addr: &str, b: &str, b_if: &str, b_addr: Option<&str>) -> Result<()> {
        ip(&["link", "add", a_if, "netns", a, "type", "veth", "peer", "name", b_if, "netns", b])?;
        ip(&["-n", a, "addr", "add", a_addr, "dev", a_if])?;
        ip(&["-n", a, "link", "set", a_if, "up"])?;
        match b_addr {
            Some(addr) => ip(&["-n", b, "addr", "add", addr, "dev", b_if])?,
            None => ip(&["-n", b, "link", "set", b_if, "master", "br0"])?,
        }
        ip(&["-n", b, "link", "set", b_if, "up"])
    }

    /// The building's namespaces and links: a namespace per floor (its router, a bridge for
    /// its rooms' nodes), per node, and for the viewer.
    fn make(plan: &Plan, rooms: &[Room]) -> Result<Self> {
        Self::remove_abandoned();
        let mut ns = Self { prefix: format!("imss{}", std::process::id()), made: Vec::new() };
        let viewer = ns.add("viewer")?;
        for f in 0..plan.floors {
            let floor = ns.add(&format!("floor-{f}"))?;
            ip(&["-n", &floor, "link", "add", "br0", "type", "bridge"])?;
            ip(&["-n", &floor, "addr", "add", &format!("{}/24", floor_gateway(f)), "dev", "br0"])?;
            ip(&["-n", &floor, "link", "set", "br0", "up"])?;
            // Floor f's uplink `up0` to floor f − 1 (where the viewer hangs for floor 0).
            let (lower, lower_if) = if f == 0 {
                (viewer.clone(), "eth0".to_owned())
            } else {
                (ns.name(&format!("floor-{}", f - 1)), format!("down{f}"))
            };
            let (upper_addr, lower_addr) = if f == 0 {
                (format!("{}/30", link_address(0, 1)), format!("{}/30", link_address(0, 2)))
            } else {
                (format!("{}/30", link_address(f, 2)), format!("{}/30", link_address(f, 1)))
            };
            Self::link(&floor, "up0", &upper_addr, &lower, &lower_if, Some(&lower_addr))?;
        }
        let mut host = [0usize; MAX_FLOORS];
        let stranger = (plan.floors - 1, STRANGER.to_owned());
        let hosts =
            rooms.iter().flat_map(|room| nodes(room).into_iter().map(|n| (room.floor, format!("{}-{n}", room.name))));
        for (f, name) in hosts.chain([stranger]) {
            host[f] += 1;
            let me = ns.add(&name)?;
            let addr = format!("10.50.{f}.{}/24", 9 + host[f]);
            Self::link(&me, "eth0", &addr, &ns.name(&format!("floor-{f}")), &format!("n{}", host[f]), None)?;
        }
        Ok(ns)
    }
}

impl Namespaces {
    /// Deletes the namespaces of earlier runs whose process is gone (a run stopped by Ctrl-C or
    /// killed leaves its `imss<pid>-…` namespaces behind).
    fn remove_abandoned() {
        let Ok(out) = Command::new("ip").args(["netns", "list"]).output() else { return };
        for line in String::from_utf8_lossy(&out.stdout).lines() {
            let Some(name) = line.split_whitespace().next() else { continue };
            let Some((pid, _)) = name.strip_prefix("imss").and_then(|rest| rest.split_once('-')) else { continue };
            let gone = pid.parse::<u32>().is_ok_and(|p| !Path::new(&format!("/proc/{p}")).exists());
            if gone {
                let _ = ip(&["netns", "del", name]);
            }
        }
    }
}

impl Drop for Namespaces {
    fn drop(&mut self) {
        for name in self.made.iter().rev() {
            let _ = ip(&["netns", "del", name]);
        }
    }
}

/// A room's nodes: `fusion`, `camera-N`, `rfid`.
fn nodes(room: &Room) -> Vec<String> {
    let mut v = vec!["fusion".to_owned()];
    v.extend((0..room.pairs).map(|n| format!("camera-{n}")));
    v.push("rfid".into());
    v
}

/// The loopback variant's links between floors: floor f's router dials `relays[f − 1]`,
/// relayed to floor f − 1's router.
struct Relays {
    port: u16,
    relays: Vec<Relay>,
}

impl Relays {
    fn open(plan: &Plan) -> Result<Self> {
        let relays = (1..plan.floors)
            .map(|f| Relay::open(([127, 0, 0, 1], plan.port + (f - 1) as u16).into()))
            .collect::<imss_net::Result<Vec<_>>>()?;
        Ok(Self { port: plan.port, relays })
    }
}

/// A secured building's certificates (one CA) and access control, in `<out>/certs`.
struct Trust {
    dir: PathBuf,
    building: imss_net::Building,
}

impl Trust {
    fn write(plan: &Plan, rooms: &[Room]) -> Result<Self> {
        let policies = rooms
            .iter()
            .map(|r| imss_net::Policy::new(&imss_net::Keys::new(&r.name)?, r.pairs as u32, &[crate::node::OBSERVER]))
            .collect::<imss_net::Result<Vec<_>>>()?;
        let building = imss_net::Building::new(BUILDING, plan.floors as u32, &[MONITOR], policies)?;
        // The routers are reached at their floor's gateway and their links' addresses.
        let mut hosts: Vec<String> = (0..plan.floors).map(floor_gateway).collect();
        hosts.extend((0..plan.floors).flat_map(|f| [link_address(f, 1), link_address(f, 2)]));
        let dir = plan.out.join("certs");
        imss_net::write_building_certificates(&dir, &building, &hosts)?;
        Ok(Self { dir, building })
    }

    /// A node's security options: the building's certificates (presenting `common_name`, or
    /// its room role's) and access control.
    fn args(&self, common_name: Option<&str>) -> Vec<String> {
        let mut v = vec![
            format!("--tls={}", self.dir.display()),
            format!("--zenoh-config={}", self.dir.join(imss_net::BUILDING_ACCESS).display()),
        ];
        v.extend(common_name.map(|cn| format!("--common-name={cn}")));
        v
    }
}

/// The command `imss node <args…>` on `host`, every option spelled out; its output to
/// `<out>/logs/<host>.log`.
fn node_command(hosts: &Hosts, host: &str, exe: &Path, args: &[String], out: &Path) -> Result<Command> {
    let mut c = hosts.command(host, exe);
    let log = std::fs::File::create(out.join("logs").join(format!("{host}.log")))?;
    c.arg("node").args(args).stdin(Stdio::null()).stdout(log.try_clone()?).stderr(log);
    Ok(c)
}

/// `imss node <args…>` started on `host` (see [`node_command`]).
fn node(hosts: &Hosts, host: &str, exe: &Path, args: &[String], out: &Path) -> Result<Reaped> {
    let mut c = node_command(hosts, host, exe, args, out)?;
    Ok(Reaped(c.spawn().with_context(|| format!("starting the {host} node"))?))
}

/// Starts the routers, the viewer, the rooms; cuts the link; waits for the rooms to end and
/// the viewer to write its record.
fn run_nodes(
    plan: &Plan,
    rooms: &[Room],
    hosts: &Hosts,
    exe: &Path,
    record: &Path,
    startup: f64,
    trust: Option<&Trust>,
) -> Result<(Option<Cut>, BTreeMap<String, Received>, usize)> {
    // The sensors' shared trigger: time 0 due once every sensor process has had time to
    // start (each simulates its room first, `startup` s here, on the machine's cores; and a
    // second more), so that no sensor runs behind its schedule for want of a core while
    // others start. The fusion nodes wait that long and their usual idle time.
    let count: usize = rooms.iter().map(|r| r.pairs + 1).sum();
    let lead = 1.0 + 1.5 * startup * count as f64 / cores();
    // The fusion nodes start before the viewer is ready: they wait for that too.
    let idle = format!("--idle={}", READY_WAIT + lead + 10.0);
    std::fs::create_dir_all(plan.out.join("logs"))?;
    let pace = format!("--pace={}", plan.pace);
    // Secured: QUIC, the building's certificates and access control; else plain TCP.
    let security = |common_name: Option<&str>| match trust {
        Some(t) => t.args(common_name),
        None => vec!["--insecure".to_owned()],
    };
    let scheme = |e: String| if trust.is_some() { e.replacen("tcp/", "quic/", 1) } else { e };
    let mut routers = Vec::new();
    for f in 0..plan.floors {
        let (listen, _) = hosts.router(f);
        let mut args = vec!["router".to_owned(), format!("--listen={}", scheme(listen))];
        args.extend(security(trust.map(|t| t.building.router(f as u32)).as_deref()));
        if f > 0 {
            args.push(format!("--connect={}", scheme(hosts.uplink(f))));
        }
        routers.push(node(hosts, &format!("floor-{f}"), exe, &args, &plan.out)?);
    }
    // The viewer first: it says `ready` once it hears every room's fusion node.
    let mut viewer_args = vec!["viewer".to_owned(), "--mode=client".into()];
    viewer_args.extend(security(trust.map(|t| t.building.viewer(MONITOR)).as_deref()));
    viewer_args.push(format!("--connect={}", scheme(hosts.uplink(0))));
    viewer_args.push(format!("--out={}", record.display()));
    viewer_args.extend(rooms.iter().map(|r| format!("--watch={}", r.name)));
    let mut c = node_command(hosts, "viewer", exe, &viewer_args, &plan.out)?;
    let mut viewer = Reaped(c.stdout(Stdio::piped()).spawn().context("starting the viewer")?);
    // Its first line, read in a thread of its own (the viewer killed below if it never comes).
    let stdout = viewer.0.stdout.take().context("the viewer's output")?;
    let (tx, said) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let line = BufReader::new(stdout).lines().next().and_then(std::result::Result::ok);
        let _ = tx.send(line);
    });
    let client = |room: &Room, role: &[String]| -> Vec<String> {
        let mut v = role.to_vec();
        v.extend([
            format!("--scenario={}", room.scenario.display()),
            format!("--room={}", room.name),
            "--mode=client".into(),
            format!("--connect={}", scheme(hosts.router(room.floor).1)),
            pace.clone(),
            "--stale=2".into(),
        ]);
        v.extend(security(None));
        v
    };
    let mut fusions = Vec::new();
    for room in rooms {
        let mut args = client(room, &["fusion".to_owned()]);
        args.extend([format!("--out={}", room.report.display()), idle.clone()]);
        if plan.tracks == Delivery::Blocking {
            args.push("--blocking-tracks".into());
        }
        let _ = std::fs::remove_file(&room.report);
        fusions.push((room.name.clone(), node(hosts, &format!("{}-fusion", room.name), exe, &args, &plan.out)?));
    }
    let ready = said.recv_timeout(Duration::from_secs_f64(READY_WAIT)).ok().flatten();
    if ready.as_deref() != Some("ready") {
        bail!("the viewer did not hear every room's fusion node within {READY_WAIT} s (it said {ready:?})");
    }
    // The stranger on the last floor, watching every room until the run is over: secured,
    // with room f0-r0's camera 0 certificate (a compromised camera); else with none.
    let last = plan.floors - 1;
    let mut stranger_args = vec![
        "viewer".to_owned(),
        "--mode=client".into(),
        format!("--connect={}", scheme(hosts.router(last).1)),
        format!("--out={}", plan.out.join("stranger.json").display()),
        format!("--stop-after={}", lead + plan.scenario.duration / plan.pace + 3.0),
    ];
    stranger_args.extend(rooms.iter().map(|r| format!("--watch={}", r.name)));
    let camera = imss_net::Role::Camera(0).common_name(&imss_net::Keys::new(&rooms[0].name)?);
    stranger_args.extend(security(Some(&camera)));
    let mut stranger = node(hosts, STRANGER, exe, &stranger_args, &plan.out)?;
    let (epoch, zero) = (format!("--epoch={}", wall_clock() + lead), Instant::now() + Duration::from_secs_f64(lead));
    let mut sensors = Vec::new();
    for room in rooms {
        for n in 0..room.pairs {
            let mut args = client(room, &["camera".to_owned(), format!("--pair={n}")]);
            args.push(epoch.clone());
            sensors.push((
                format!("{} camera {n}", room.name),
                node(hosts, &format!("{}-camera-{n}", room.name), exe, &args, &plan.out)?,
            ));
        }
        let mut args = client(room, &["rfid".to_owned()]);
        args.push(epoch.clone());
        sensors
            .push((format!("{} rfid", room.name), node(hosts, &format!("{}-rfid", room.name), exe, &args, &plan.out)?));
    }
    let cut = match plan.cut.filter(|_| plan.floors > 1) {
        Some((at, gone)) => {
            let due = zero + Duration::from_secs_f64(at / plan.pace);
            std::thread::sleep(due.saturating_duration_since(Instant::now()));
            hosts.set_link(true)?;
            let down = wall_clock();
            std::thread::sleep(Duration::from_secs_f64(gone / plan.pace));
            hosts.set_link(false)?;
            println!("the link between floors 1 and 0 was down for {:.1} s", wall_clock() - down);
            Some(Cut { down, up: wall_clock() })
        }
        None => None,
    };
    for (name, mut child) in sensors.into_iter().chain(fusions) {
        if !child.0.wait()?.success() {
            bail!("the {name} node failed");
        }
    }
    if !viewer.0.wait()?.success() {
        bail!("the viewer failed");
    }
    if !stranger.0.wait()?.success() {
        bail!("the stranger's viewer failed");
    }
    drop(routers);
    let read = |path: &Path| -> Result<BTreeMap<String, Received>> {
        let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        Ok(serde_json::from_str(&text)?)
    };
    let strange: usize = read(&plan.out.join("stranger.json"))?.values().map(BTreeMap::len).sum();
    Ok((cut, read(record)?, strange))
}

/// The last lines of every process's log (a failed run's output folder is not kept).
fn log_tails(dir: &Path) -> String {
    let mut out = String::from("the nodes' last output lines:");
    let mut logs: Vec<PathBuf> = std::fs::read_dir(dir).into_iter().flatten().flatten().map(|e| e.path()).collect();
    logs.sort();
    for log in logs {
        let text = std::fs::read_to_string(&log).unwrap_or_default();
        let lines: Vec<&str> = text.lines().collect();
        let name = log.file_stem().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        for line in &lines[lines.len().saturating_sub(5)..] {
            out.push_str(&format!("\n  {name}: {line}"));
        }
    }
    out
}

/// The cores this machine gives (at least one).
fn cores() -> f64 {
    std::thread::available_parallelism().map_or(1, std::num::NonZero::get) as f64
}

/// p50 and p99 of `v` (s), in ms.
fn ms(v: &[f64]) -> (f64, f64) {
    let q = |p| quantile(v, p).map_or(f64::NAN, |x| 1e3 * x);
    (q(0.5), q(0.99))
}

/// Compares each room's fused tracks with its in-process run, and what the viewer received
/// with what was published.
fn compare(
    rooms: &[Room],
    network: Network,
    cut: Option<Cut>,
    received: &BTreeMap<String, Received>,
) -> Result<BuildingReport> {
    let mut out = Vec::new();
    let (mut all_fusion, mut all_steady, mut all_viewer) = (Vec::new(), Vec::new(), Vec::new());
    let empty = Received::new();
    for room in rooms {
        let text =
            std::fs::read_to_string(&room.report).with_context(|| format!("reading {}", room.report.display()))?;
        let report: FusionReport = serde_json::from_str(&text)?;
        let tracks = &report.tracks;
        let differ = differing(tracks, &room.local);
        let got = received.get(&room.name).unwrap_or(&empty);
        let frames = room.local.len();
        let (unseen, outside) = unseen(got, frames, room.floor, cut);
        let altered = got.iter().filter(|(k, v)| tracks.get(**k as usize).is_some_and(|t| *t != v.0)).count();
        let delivery: Vec<f64> = got.values().map(|v| v.2 - v.1).collect();
        // The latency of what the cut did not touch.
        let steady: Vec<f64> = got.values().filter(|v| !touched(cut, room.floor, v.1)).map(|v| v.2 - v.1).collect();
        all_fusion.extend(report.latency.iter().copied());
        let warm = (WARM_UP * room.fps) as usize;
        let steady_fusion = report.latency.get(warm..).unwrap_or_default();
        all_steady.extend(steady_fusion.iter().copied());
        all_viewer.extend(steady.iter().copied());
        out.push(RoomReport {
            room: room.name.clone(),
            floor: room.floor,
            frames,
            differ,
            seen: got.len(),
            unseen,
            unseen_outside_cut: outside,
            altered,
            fusion_ms: ms(&report.latency),
            fusion_steady_ms: ms(steady_fusion),
            viewer_ms: ms(&steady),
            viewer_worst_ms: 1e3 * delivery.iter().copied().fold(0.0, f64::max),
        });
    }
    Ok(BuildingReport {
        network,
        secure: false,
        stranger: 0,
        cut,
        rooms: out,
        fusion_ms: ms(&all_fusion),
        fusion_steady_ms: ms(&all_steady),
        viewer_ms: ms(&all_viewer),
    })
}
