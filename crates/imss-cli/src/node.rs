//! `imss node`: the room as separate processes over Zenoh.
//!
//! - `node fusion` listens (by default on `tcp/127.0.0.1:PORT`; `--listen ENDPOINT` for
//!   another), fuses, and writes its report (`--out`).
//! - `node camera --pair N` and `node rfid` connect to it (`--connect ENDPOINT`, by default
//!   the fusion node's loopback port), wait for its heartbeat, and publish
//!   their part of the scenario's simulated sensors (`--pace` simulated seconds per wall second,
//!   `--drop/--reorder/--duplicate` faults, `--from/--to` frames).
//! - `--moving`: the room runs the scenario's moving pairs; the fusion node sends them rail
//!   commands and the camera nodes follow them.
//! - `node all` starts the fusion node and every sensor as child processes, optionally kills
//!   camera 0 for a while and restarts it (`--kill-at`, `--kill-for`, in simulated seconds),
//!   or kills the fusion node and restarts it from its checkpoint (`--kill-fusion-at`,
//!   `--kill-fusion-for`), while an observer session records the published tracks and
//!   events (printing each event as it arrives, a repeat dropped by its identity); it then
//!   compares the fused tracks with the in-process run of the same scenario: with no faults
//!   and no kill they must be identical, no frame may carry a label twice, and with every
//!   sensor message delivered (a fusion restart included) the events must be the in-process
//!   run's, each once, and no other but new events reported after a fusion restart that
//!   repeat none (the messages sent while it was down are lost, so it may see other tracks;
//!   `imss_net::loopback::events_against`; exit 1 otherwise). `--evening` runs the built-in
//!   evening with its scripted falls.
//!
//! - `node router` runs a Zenoh router (a floor's, `docs/scaling.md`) on `--listen`,
//!   connected to the routers given by `--connect`, until it is stopped.
//! - `node certs --out DIR` writes a throwaway CA and a certificate for every node of the room
//!   (and each `--viewer`), for development and tests; `--building NAME --floors F --rooms
//!   R1,R2,…` one CA for a building's rooms, floor routers and `--viewer`s, and the building's
//!   access control (`access.json5`).
//! - `node viewer --watch ROOM…` records rooms' tracks; `node building` runs floors of rooms.
//!
//! Beyond loopback a node needs `--tls DIR` (mutual TLS with the room's certificates, and the
//! room's access control, or a `--zenoh-config` file's: a building's; `--common-name` picks a
//! floor router's or building viewer's certificate; see `docs/security.md`) or `--insecure`;
//! `node all --secure` and `node building --secure` run with throwaway certificates.
//!
//! Rejected messages are logged to stderr (`RUST_LOG`, default `imss_net=warn`).

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::{Child, Command};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Duration;

use anyhow::{Context as _, Result, bail};

use crate::building;
use imss_net::{
    Alert, AlertId, Body, Building, Bus, BusParams, Delivery, Durability, Faults, FusionNodeParams, FusionParams,
    FusionReport, Keys, NodeId, Policy, SensorParams, SessionMode, TlsFiles, ZenohBus, await_fusion, decode,
    run_fusion, run_moving_sensor, run_sensor, security, write_building_certificates, write_room_certificates,
};
use imss_system::Dithering;
use imss_system::limits::MAX_DURATION;
use imss_system::{Mode, Scenario, System, Track};

/// Command-line options of `imss node`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Which node.
    #[command(subcommand)]
    pub role: Role,
    /// The scenario file (JSON); the built-in care-home room when absent.
    #[arg(long, global = true)]
    pub scenario: Option<PathBuf>,
    /// The built-in care-home evening (scripted falls, bed, leaving the room: the events'
    /// scenario) rather than the care-home room.
    #[arg(long, global = true, conflicts_with = "scenario")]
    pub evening: bool,
    /// Shorten the scenario to this many seconds.
    #[arg(long, global = true)]
    pub duration: Option<f64>,
    /// The room's name (key expressions `imss/<room>/…`).
    #[arg(long, global = true, default_value = "room-1")]
    pub room: String,
    /// The fusion node's loopback port.
    #[arg(long, global = true, default_value_t = 17447)]
    pub port: u16,
    /// Simulated seconds per wall second of the sensors (0: as fast as possible).
    #[arg(long, global = true, default_value_t = 10.0)]
    pub pace: f64,
    /// Probability that a sensor message is lost.
    #[arg(long, global = true, default_value_t = 0.0)]
    pub drop: f64,
    /// Probability that a sensor message is reordered.
    #[arg(long, global = true, default_value_t = 0.0)]
    pub reorder: f64,
    /// Probability that a sensor message is duplicated.
    #[arg(long, global = true, default_value_t = 0.0)]
    pub duplicate: f64,
    /// First frame a sensor sends.
    #[arg(long, global = true, default_value_t = 0)]
    pub from: u64,
    /// One past the last frame a sensor sends.
    #[arg(long, global = true)]
    pub to: Option<u64>,
    /// The fusion node's stale timeout (wall s).
    #[arg(long, global = true, default_value_t = 0.5)]
    pub stale: f64,
    /// Where the fusion node writes its report (JSON).
    #[arg(long, global = true)]
    pub out: Option<PathBuf>,
    /// `all`: kill camera 0 once the fusion node has published the tracks of this simulated
    /// time (s)…
    #[arg(long, global = true)]
    pub kill_at: Option<f64>,
    /// …for this long (simulated s), then restart it.
    #[arg(long, global = true, default_value_t = 10.0)]
    pub kill_for: f64,
    /// `all`: kill the fusion node once it has published the tracks of this simulated time (s;
    /// after camera 0 is back, when both are killed)…
    #[arg(long, global = true)]
    pub kill_fusion_at: Option<f64>,
    /// …for this long (simulated s), then restart it from its checkpoint.
    #[arg(long, global = true, default_value_t = 3.0)]
    pub kill_fusion_for: f64,
    /// The fusion node's checkpoint file (JSON lines): resumed from when it exists.
    #[arg(long, global = true)]
    pub checkpoint: Option<PathBuf>,
    /// The fusion node writes a new snapshot to its checkpoint every this many frames (0:
    /// never; the file then holds every frame since the start).
    #[arg(long, global = true, default_value_t = 250)]
    pub snapshot_every: u64,
    /// The fusion node syncs every batch it appends to its checkpoint to the disk (survives a
    /// power cut; without, a batch survives the process dying).
    #[arg(long, global = true)]
    pub sync: bool,
    /// Run the scenario's moving pairs, steered by the fusion node's rail commands.
    #[arg(long, global = true)]
    pub moving: bool,
    /// A Zenoh endpoint to listen on (repeatable; the fusion node's default is
    /// `tcp/127.0.0.1:PORT`, or `quic/…` with `--tls`).
    #[arg(long, global = true)]
    pub listen: Vec<String>,
    /// A Zenoh endpoint to connect to (repeatable; a sensor's default is the fusion node's
    /// loopback port).
    #[arg(long, global = true)]
    pub connect: Vec<String>,
    /// The Zenoh session mode.
    #[arg(long, global = true, value_enum, default_value_t = ModeArg::Peer)]
    pub mode: ModeArg,
    /// A Zenoh configuration file (JSON5) to start from; the options above apply over it. An
    /// `access_control` section there (a building's, from `node certs --building`) replaces
    /// the room's generated one.
    #[arg(long, global = true)]
    pub zenoh_config: Option<PathBuf>,
    /// Mutual TLS and the room's access control, with the certificates in this folder (as
    /// `node certs` writes them: `ca.pem`, and `<common name>.pem`/`.key` per node).
    #[arg(long, global = true)]
    pub tls: Option<PathBuf>,
    /// With `--tls`: present the certificate of this common name in the folder (a building's
    /// floor router or viewer, e.g. `imss.home.router.floor-1`) rather than the role's in
    /// `--room`.
    #[arg(long, global = true)]
    pub common_name: Option<String>,
    /// A viewer allowed to receive the room's tracks (repeatable; `all` observes as
    /// `observer`, which is always allowed; with `certs --building`, a viewer of the whole
    /// building).
    #[arg(long = "viewer", global = true)]
    pub viewers: Vec<String>,
    /// Listen or connect beyond loopback without TLS and access control.
    #[arg(long, global = true)]
    pub insecure: bool,
    /// `all`, `load`: run the room(s) with throwaway certificates and the generated access
    /// control (mutual TLS over QUIC).
    #[arg(long, global = true)]
    pub secure: bool,
    /// The fusion node publishes its tracks and heartbeats blocking rather than droppable (a
    /// stalled link towards a viewer then stalls the room: for tests).
    #[arg(long, global = true)]
    pub blocking_tracks: bool,
    /// The fusion node ends (flushing what it holds) after this long with nothing received
    /// (wall s).
    #[arg(long, global = true, default_value_t = 10.0)]
    pub idle: f64,
    /// A sensor's shared trigger clock: the wall-clock time (s since the Unix epoch) at which
    /// the run's time 0 is due, so that a room's sensors started at different moments send
    /// each frame together (with a pace).
    #[arg(long, global = true)]
    pub epoch: Option<f64>,
    /// `certs`: a host name or address the nodes are reached at, beyond loopback
    /// (repeatable).
    #[arg(long = "host", global = true)]
    pub hosts: Vec<String>,
}

/// A Zenoh session mode, as a flag.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ModeArg {
    /// A peer.
    Peer,
    /// A client of a router.
    Client,
}

/// How long the fusion node keeps its session open after its last tracks (see
/// `docs/security.md`, on QUIC).
pub const FUSION_LINGER: Duration = Duration::from_millis(500);

/// The viewer `node all` observes the room as.
pub const OBSERVER: &str = "observer";

/// The node to run.
#[derive(Debug, Clone, clap::Subcommand)]
pub enum Role {
    /// A camera pair's node.
    Camera {
        /// The pair (0-based, as planned).
        #[arg(long)]
        pair: u32,
    },
    /// The RFID readers' node.
    Rfid,
    /// The fusion node.
    Fusion,
    /// The whole room, each node a process.
    All,
    /// A Zenoh router: listens on `--listen`, connects to the routers in `--connect`, and
    /// routes until it is stopped (with `--tls`, enforcing the room's access control, or the
    /// `--zenoh-config` file's: a building's).
    Router,
    /// Writes a throwaway CA and the room's node certificates to `--out` (a folder); with
    /// `--building`, one CA for a building's rooms, its floor routers and its viewers, and the
    /// building's access control (`access.json5`, for every node's `--zenoh-config`).
    Certs {
        /// The building (its routers' and viewers' common names are
        /// `imss.<building>.router.floor-<f>` and `imss.<building>.viewer.<name>`).
        #[arg(long)]
        building: Option<String>,
        /// With `--building`: its floors (a router each).
        #[arg(long, default_value_t = 1)]
        floors: u32,
        /// With `--building`: its rooms (comma-separated, or repeated), each running the
        /// `--scenario`.
        #[arg(long, value_delimiter = ',')]
        rooms: Vec<String>,
    },
    /// A viewer: records the tracks of the `--watch` rooms (per frame, with their publishing
    /// and receipt times) to `--out` (JSON) and their events (each alert once, a repeat dropped
    /// by its identity; printed to stderr as they arrive) beside it (`.events.json`); prints
    /// `ready` once it hears every room's fusion node, and ends when the rooms have been quiet
    /// for 3 s.
    Viewer {
        /// A room to record (repeatable).
        #[arg(long, required = true)]
        watch: Vec<String>,
        /// End after this long (wall s) whatever it heard (a rogue that may hear nothing).
        #[arg(long)]
        stop_after: Option<f64>,
    },
    /// A building: `floors` floors with a router each and `rooms` rooms per floor, every node
    /// a process in a network namespace of its own (as root; on loopback otherwise, or with
    /// `--loopback`), a viewer on floor 0's router, the link between floors 1 and 0 cut for a
    /// while; checks every room's tracks against its in-process run and what the viewer lost
    /// against the cut (`crate::building`); with `--secure`, over mutual TLS with one CA and
    /// the building's access control (in namespaces only). Writes `--out`/building.json.
    Building {
        /// Floors (a router each).
        #[arg(long, default_value_t = 2)]
        floors: usize,
        /// Rooms per floor.
        #[arg(long, default_value_t = 2)]
        rooms: usize,
        /// The link between floors 1 and 0 cut at this simulated time (s)…
        #[arg(long, default_value_t = 6.0)]
        cut_at: f64,
        /// …for this long (simulated s); 0: not cut.
        #[arg(long, default_value_t = 5.0)]
        cut_for: f64,
        /// Run on loopback even as root.
        #[arg(long)]
        loopback: bool,
    },
    /// A load test: `rooms` rooms at once in this process (a Zenoh session per node, loopback),
    /// each a fusion node and its sensors; prints the detections per second the fusion nodes
    /// sustained and the publish-to-tracks latency (p50, p99).
    Load {
        /// Rooms run at once.
        #[arg(long, default_value_t = 1)]
        rooms: usize,
    },
}

/// The largest pace (simulated seconds per wall second) and room count of one run.
pub const MAX_PACE: f64 = 1e4;
/// The most rooms `node load` runs at once.
pub const MAX_ROOMS: usize = 64;

impl Args {
    /// How the fusion node publishes its tracks and heartbeats (`--blocking-tracks`).
    pub fn delivery(&self) -> Delivery {
        if self.blocking_tracks { Delivery::Blocking } else { Delivery::Droppable }
    }

    /// Checks every option before any process or session starts; the error names the flag.
    ///
    /// # Errors
    /// A non-finite, negative or out-of-range number; `--from` not before `--to`; `--port 0`.
    pub fn check(&self) -> Result<()> {
        let finite = |flag: &str, v: f64, lo: f64, hi: f64, open_lo: bool| -> Result<()> {
            let ok = v.is_finite() && v <= hi && if open_lo { v > lo } else { v >= lo };
            if !ok {
                let low = if open_lo { format!("above {lo}") } else { format!("at least {lo}") };
                bail!("--{flag} must be a finite number {low} and at most {hi} (got {})", imss_core::Shown(v));
            }
            Ok(())
        };
        finite("pace", self.pace, 0.0, MAX_PACE, false)?;
        if self.pace == 0.0 && (self.kill_at.is_some() || self.kill_fusion_at.is_some()) {
            bail!(
                "--pace 0 runs as fast as possible, so a kill at a simulated time cannot be timed: give a pace above 0"
            );
        }
        for (flag, p) in [("drop", self.drop), ("reorder", self.reorder), ("duplicate", self.duplicate)] {
            finite(flag, p, 0.0, 1.0, false)?;
        }
        finite("stale", self.stale, 0.0, 3600.0, true)?;
        finite("idle", self.idle, 0.0, 3600.0, true)?;
        if let Some(e) = self.epoch {
            finite("epoch", e, 0.0, f64::MAX, true)?;
        }
        if let Some(d) = self.duration {
            finite("duration", d, 0.0, MAX_DURATION, true)?;
        }
        let horizon = MAX_DURATION;
        if let Some(at) = self.kill_at {
            finite("kill-at", at, 0.0, horizon, false)?;
        }
        finite("kill-for", self.kill_for, 0.0, horizon, true)?;
        if let Some(at) = self.kill_fusion_at {
            finite("kill-fusion-at", at, 0.0, horizon, false)?;
        }
        finite("kill-fusion-for", self.kill_fusion_for, 0.0, horizon, true)?;
        if let Some(to) = self.to {
            if to <= self.from {
                bail!("--to ({to}) must be above --from ({}): the frames [from, to) would be empty", self.from);
            }
        }
        if matches!(self.role, Role::All) && (self.from != 0 || self.to.is_some()) {
            bail!(
                "--from and --to choose the frames of one sensor node; `node all` runs the whole scenario (shorten it with --duration)"
            );
        }
        if matches!(self.role, Role::All | Role::Building { .. })
            && !(self.listen.is_empty() && self.connect.is_empty())
        {
            bail!(
                "`node all` and `node building` choose their own endpoints; --listen and --connect are for single nodes"
            );
        }
        if let Role::Building { floors, rooms, cut_at, cut_for, .. } = self.role {
            if floors == 0 || floors > building::MAX_FLOORS {
                bail!("--floors must be between 1 and {} (got {floors})", building::MAX_FLOORS);
            }
            if rooms == 0 || rooms > building::MAX_ROOMS_PER_FLOOR {
                bail!("--rooms must be between 1 and {} (got {rooms})", building::MAX_ROOMS_PER_FLOOR);
            }
            finite("cut-at", cut_at, 0.0, MAX_DURATION, false)?;
            finite("cut-for", cut_for, 0.0, MAX_DURATION, false)?;
            if self.pace == 0.0 {
                bail!("--pace 0 runs as fast as possible, so the cut cannot be timed: give a pace above 0");
            }
        }
        if self.secure && !matches!(self.role, Role::All | Role::Load { .. } | Role::Building { .. }) {
            bail!(
                "--secure is for `node all`, `node load` and `node building`; a single node takes --tls DIR (make one with `node certs`)"
            );
        }
        if self.common_name.is_some() && self.tls.is_none() {
            bail!("--common-name names a certificate in the --tls folder: give --tls DIR");
        }
        if let Role::Viewer { stop_after: Some(s), .. } = self.role {
            finite("stop-after", s, 0.0, MAX_DURATION, true)?;
        }
        if self.port == 0 {
            bail!("--port 0 would listen on a port the other nodes cannot know: give a port (1-65535)");
        }
        if let Role::Load { rooms } = self.role {
            if rooms == 0 || rooms > MAX_ROOMS {
                bail!("--rooms must be between 1 and {MAX_ROOMS} (got {rooms})");
            }
        }
        Ok(())
    }
}

fn scenario(args: &Args) -> Result<Scenario> {
    let mut s = match &args.scenario {
        Some(p) => {
            let text = std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            Scenario::from_json(&text).with_context(|| format!("in {}", p.display()))?
        }
        None if args.evening => Scenario::care_home_evening(),
        None => Scenario::care_home(),
    };
    if let Some(d) = args.duration {
        s.duration = d;
        imss_system::Validate::validate(&s)?;
    }
    Ok(s)
}

/// The room's access-control policy: its camera pairs (fixed or moving), the RFID and fusion
/// nodes, the observer and the `--viewer`s.
fn policy(args: &Args, system: &System) -> Result<Policy> {
    let mut viewers: Vec<&str> = vec![OBSERVER];
    viewers.extend(args.viewers.iter().map(String::as_str).filter(|v| *v != OBSERVER));
    Ok(Policy::new(&Keys::new(&args.room)?, cameras(args, system), &viewers)?)
}

/// The camera pairs a room's policy names: the scenario's moving pairs with `--moving`, else
/// its fixed ones.
fn cameras(args: &Args, system: &System) -> u32 {
    (if args.moving { system.scenario().moving.pairs } else { system.views().len() }) as u32
}

/// A building's trust: its `rooms` (each running `system`'s scenario, observed as
/// [`OBSERVER`]), `floors` routers and the `--viewer`s of the whole building.
pub fn building_trust(args: &Args, system: &System, name: &str, floors: u32, rooms: &[String]) -> Result<Building> {
    let policies = rooms
        .iter()
        .map(|r| Policy::new(&Keys::new(r)?, cameras(args, system), &[OBSERVER]))
        .collect::<Result<Vec<_>, _>>()?;
    let viewers: Vec<&str> = args.viewers.iter().map(String::as_str).collect();
    Ok(Building::new(name, floors, &viewers, policies)?)
}

/// The session parameters of `role`: the flags' endpoints (or the loopback default: a
/// listening node on `PORT`, a connecting one to it), mode, Zenoh file, and with `--tls` the
/// role's certificate and the room's policy (of `system`).
fn session(
    args: &Args,
    keys: &Keys,
    system: Option<&System>,
    role: &security::Role,
    listens: bool,
) -> Result<BusParams> {
    let scheme = if args.tls.is_some() { "quic" } else { "tcp" };
    let default = vec![format!("{scheme}/127.0.0.1:{}", args.port)];
    let or_default = |v: &Vec<String>, default_here: bool| {
        if v.is_empty() && default_here && args.zenoh_config.is_none() { default.clone() } else { v.clone() }
    };
    // A client reaches the network through the router it connects to: it listens nowhere.
    let client = args.mode == ModeArg::Client;
    let mut p = BusParams {
        listen: or_default(&args.listen, listens && !client),
        connect: or_default(&args.connect, !listens),
        mode: match args.mode {
            ModeArg::Peer => SessionMode::Peer,
            ModeArg::Client => SessionMode::Client,
        },
        zenoh_config: args.zenoh_config.clone(),
        insecure: args.insecure,
        ..BusParams::default()
    };
    if let Some(dir) = &args.tls {
        p.tls = Some(match &args.common_name {
            Some(cn) => TlsFiles::named(dir, cn),
            None => TlsFiles::in_folder(dir, keys, role),
        });
        // The configuration file's access control (a building's) stands where it has one.
        if let Some(system) = system {
            if !p.file_access_control()? {
                p.access = Some(policy(args, system)?);
            }
        }
    }
    Ok(p)
}

fn out_path(args: &Args) -> PathBuf {
    args.out.clone().unwrap_or_else(|| PathBuf::from("imss-net").join("fusion.json"))
}

/// Runs the task; `Ok(false)` when `all` finds tracks that differ from the in-process run
/// although nothing was lost.
///
/// # Errors
/// Invalid scenarios or options; transport failures; a child process that fails.
pub fn run(args: &Args) -> Result<bool> {
    args.check()?;
    let keys = Keys::new(&args.room)?;
    log_to_stderr();
    match &args.role {
        Role::All => return all(args),
        Role::Load { rooms } => return load(args, *rooms),
        Role::Viewer { watch, stop_after } => viewer(args, watch, *stop_after)?,
        &Role::Building { floors, rooms, cut_at, cut_for, loopback } => {
            let folder = crate::output::OutputFolder::claim(
                &args.out.clone().unwrap_or_else(|| PathBuf::from("imss-building")),
            )?;
            let mut plan = building::Plan {
                floors,
                rooms,
                scenario: scenario(args)?,
                pace: args.pace,
                cut: (cut_for > 0.0).then_some((cut_at, cut_for)),
                loopback,
                secure: args.secure,
                tracks: args.delivery(),
                port: args.port,
                out: PathBuf::new(),
            };
            let report = folder.write("imss node building", |dir| {
                plan.out = dir.to_path_buf();
                building::run(&plan)
            })?;
            print_building(&report);
            return Ok(report.passed());
        }
        Role::Certs { building, floors, rooms } => {
            let dir = args.out.clone().context("`node certs` needs --out DIR")?;
            let system = System::new(scenario(args)?)?;
            let written = match building {
                Some(name) => write_building_certificates(
                    &dir,
                    &building_trust(args, &system, name, *floors, rooms)?,
                    &args.hosts,
                )?,
                None if rooms.is_empty() => write_room_certificates(&dir, &policy(args, &system)?, &args.hosts)?,
                None => bail!("--rooms names a building's rooms: give --building NAME"),
            };
            println!("wrote {} files to {} (a throwaway CA: for development and tests)", written.len(), dir.display());
        }
        Role::Router => {
            // The room's router: its own certificate, and the room's policy enforced for
            // every node that connects to it (or the configuration file's: a building's). The
            // scenario only where the room's policy is made from it.
            let file = BusParams { zenoh_config: args.zenoh_config.clone(), ..BusParams::default() };
            let system = if args.tls.is_some() && !file.file_access_control()? {
                Some(System::new(scenario(args)?)?)
            } else {
                None
            };
            let params = BusParams {
                mode: SessionMode::Router,
                ..session(args, &keys, system.as_ref(), &security::Role::Router, true)?
            };
            if params.listen.is_empty() {
                bail!("a router needs --listen ENDPOINT");
            }
            let listening = params.listen.clone();
            let _bus = ZenohBus::open(&params.check()?, &[])?;
            println!("router on {listening:?}; stop it with Ctrl-C");
            loop {
                std::thread::sleep(Duration::from_secs(3600));
            }
        }
        Role::Fusion => {
            let system = System::new(scenario(args)?)?;
            let bus = ZenohBus::open(
                &session(args, &keys, Some(&system), &security::Role::Fusion, true)?.check()?,
                &[format!("imss/{}/camera/*", args.room), format!("imss/{}/rfid/*", args.room)],
            )?;
            if let Some(dir) = args.checkpoint.as_deref().and_then(std::path::Path::parent) {
                std::fs::create_dir_all(dir)?;
            }
            let fusion =
                FusionParams { stale_after: args.stale, moving: args.moving, ..FusionParams::default() }.check()?;
            let opts = FusionNodeParams {
                fusion,
                idle: Duration::from_secs_f64(args.idle),
                checkpoint: args.checkpoint.clone(),
                durability: if args.sync { Durability::Disk } else { Durability::Process },
                snapshot_every: args.snapshot_every,
                stop_after: None,
                tracks: args.delivery(),
            }
            .check()?;
            let report = run_fusion(&bus, &system, &keys, &opts)?;
            // A QUIC connection drops what it has not delivered when its session closes, and
            // nothing acknowledges the last tracks: they get a moment to leave, then the
            // session is closed (not dropped as the process ends).
            std::thread::sleep(FUSION_LINGER);
            bus.close()?;
            let out = out_path(args);
            if let Some(dir) = out.parent() {
                std::fs::create_dir_all(dir)?;
            }
            std::fs::write(&out, serde_json::to_string(&report)?)?;
            let c = report.counters;
            println!(
                "fusion: frames {}–{} in {:.2} s; missing {}, duplicate {}, late {}, malformed {}, stale events {}, rail commands {}",
                report.first,
                c.frames,
                report.seconds,
                c.missing,
                c.duplicate,
                c.late,
                c.malformed,
                c.stale,
                report.rail.len()
            );
        }
        role => {
            let node = match role {
                Role::Camera { pair } => NodeId::Camera(*pair),
                _ => NodeId::Rfid,
            };
            let system = System::new(scenario(args)?)?;
            let bus = ZenohBus::open(
                &session(args, &keys, Some(&system), &security::Role::of(node), false)?.check()?,
                &[keys.sensor(NodeId::Fusion), keys.rail()],
            )?;
            // A node that joins a running room starts where the room is.
            let live = await_fusion(&bus, &keys, Duration::from_secs(30))?;
            let faults = Faults { drop: args.drop, reorder: args.reorder, duplicate: args.duplicate, seed: 2011 };
            let from = args.from.max(live);
            let opts = SensorParams {
                pace: args.pace,
                from,
                to: args.to,
                faults,
                epoch: args.epoch,
                ..SensorParams::default()
            }
            .check()?;
            let r = if args.moving {
                run_moving_sensor(&bus, &keys, node, &system, &opts)?
            } else {
                run_sensor(&bus, &keys, node, &system.simulate(Dithering::Off)?, &opts)?
            };
            bus.close()?;
            println!(
                "{node:?}: {} messages, {} bytes, {} dropped, {} rail commands taken",
                r.sent, r.bytes, r.dropped, r.commands
            );
        }
    }
    Ok(true)
}

/// Records the tracks of `rooms` (see [`Role::Viewer`]).
fn viewer(args: &Args, rooms: &[String], stop_after: Option<f64>) -> Result<()> {
    let fps = scenario(args)?.frame_rate;
    let keys = rooms.iter().map(|r| Keys::new(r)).collect::<std::result::Result<Vec<_>, _>>()?;
    let subscribe: Vec<String> = keys.iter().flat_map(|k| [k.tracks(), k.events(), k.sensor(NodeId::Fusion)]).collect();
    let name = args.viewers.first().map_or(OBSERVER, String::as_str);
    let role = security::Role::Viewer(name.into());
    let bus = ZenohBus::open(&session(args, &keys[0], None, &role, false)?.check()?, &subscribe)?;
    let mut record: BTreeMap<String, building::Received> = rooms.iter().map(|r| (r.clone(), BTreeMap::new())).collect();
    let mut alerts: BTreeMap<String, BTreeMap<AlertId, Alert>> =
        rooms.iter().map(|r| (r.clone(), BTreeMap::new())).collect();
    let mut repeats = 0usize;
    let mut heard = std::collections::BTreeSet::new();
    let (mut ready, mut last) = (false, std::time::Instant::now());
    let started = std::time::Instant::now();
    let deadline = started + Duration::from_secs(3600);
    let stop = stop_after.map(|s| started + Duration::from_secs_f64(s));
    while last.elapsed() < Duration::from_secs(3) || !ready {
        if stop.is_some_and(|s| std::time::Instant::now() > s) {
            break;
        }
        if std::time::Instant::now() > deadline {
            bail!("the viewer ran for an hour");
        }
        let Some((_, bytes)) = bus.recv(Duration::from_millis(20))? else { continue };
        let Ok(e) = decode(&bytes, fps) else { continue };
        last = std::time::Instant::now();
        match e.body {
            Body::Tracks { tracks } => {
                if let Some(r) = record.get_mut(&e.room) {
                    r.insert(e.frame, (tracks, e.sent, imss_net::wall_clock()));
                }
            }
            Body::Events { events } => {
                if let Some(r) = alerts.get_mut(&e.room) {
                    for a in first_copies(r, events, &mut repeats) {
                        eprintln!("{}: {}", e.room, alert_line(&a));
                    }
                }
            }
            Body::Heartbeat if !ready => {
                heard.insert(e.room);
                if heard.len() == rooms.len() {
                    ready = true;
                    // The only line on stdout: what `node building` waits for.
                    println!("ready");
                }
            }
            _ => {}
        }
    }
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("viewer.json"));
    std::fs::write(&out, serde_json::to_string(&record)?)?;
    let events = out.with_extension("events.json");
    let listed: BTreeMap<&String, Vec<&Alert>> = alerts.iter().map(|(r, a)| (r, a.values().collect())).collect();
    std::fs::write(&events, serde_json::to_string(&listed)?)?;
    let n: usize = record.values().map(BTreeMap::len).sum();
    let m: usize = alerts.values().map(BTreeMap::len).sum();
    eprintln!(
        "viewer: {n} frames' tracks of {} rooms written to {}, {m} events ({repeats} repeats dropped by their identity) to {}",
        rooms.len(),
        out.display(),
        events.display()
    );
    Ok(())
}

/// The building's result, a line per room.
fn print_building(r: &building::BuildingReport) {
    match &r.network {
        building::Network::Namespaces => println!("building: every node in a network namespace of its own"),
        building::Network::Loopback { why } => println!("building: on loopback ({why})"),
    }
    if r.secure {
        println!(
            "secured (mutual TLS, one building CA, the building's access control): a stranger with a camera's certificate received {} track messages",
            r.stranger
        );
    } else {
        println!("plain TCP: a stranger with no certificate received {} track messages", r.stranger);
    }
    if let Some(c) = r.cut {
        println!("the link between floors 1 and 0 was down for {:.1} s", c.up - c.down);
    }
    for room in &r.rooms {
        println!(
            "{} (floor {}): {} frames, {} differ from the in-process run; the viewer saw {}, missed {} ({} outside the cut), {} altered; fusion latency p50 {:.2} ms p99 {:.2} ms (after the warm-up p99 {:.2} ms), to the viewer p50 {:.2} ms p99 {:.2} ms, worst {:.0} ms",
            room.room,
            room.floor,
            room.frames,
            room.differ,
            room.seen,
            room.unseen,
            room.unseen_outside_cut,
            room.altered,
            room.fusion_ms.0,
            room.fusion_ms.1,
            room.fusion_steady_ms.1,
            room.viewer_ms.0,
            room.viewer_ms.1,
            room.viewer_worst_ms
        );
    }
    println!(
        "every room: fusion latency p50 {:.2} ms p99 {:.2} ms (after the first {} s: p50 {:.2} ms p99 {:.2} ms); to the viewer p50 {:.2} ms p99 {:.2} ms; {}",
        r.fusion_ms.0,
        r.fusion_ms.1,
        building::WARM_UP,
        r.fusion_steady_ms.0,
        r.fusion_steady_ms.1,
        r.viewer_ms.0,
        r.viewer_ms.1,
        if r.passed() { "passed" } else { "FAILED" }
    );
}

/// Logs to stderr (`RUST_LOG`, default `imss_net=warn`: the rejected messages), in colour on
/// a terminal only.
fn log_to_stderr() {
    use std::io::IsTerminal as _;
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("imss_net=warn"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .try_init();
}

/// Spawns `imss node <role…>` (this executable) with the shared options.
fn spawn(args: &Args, role: &[&str], extra: &[String]) -> Result<Child> {
    let exe = std::env::current_exe()?;
    let mut cmd = Command::new(exe);
    cmd.arg("node").args(role);
    let mut flag = |name: &str, value: String| {
        cmd.arg(format!("--{name}={value}"));
    };
    if let Some(s) = &args.scenario {
        flag("scenario", s.display().to_string());
    }
    if let Some(d) = args.duration {
        flag("duration", d.to_string());
    }
    flag("room", args.room.clone());
    flag("port", args.port.to_string());
    for (name, v) in [
        ("pace", args.pace),
        ("drop", args.drop),
        ("reorder", args.reorder),
        ("duplicate", args.duplicate),
        ("stale", args.stale),
    ] {
        flag(name, v.to_string());
    }
    flag("snapshot-every", args.snapshot_every.to_string());
    if let Some(dir) = &args.tls {
        flag("tls", dir.display().to_string());
    }
    if let Some(file) = &args.zenoh_config {
        flag("zenoh-config", file.display().to_string());
    }
    for v in &args.viewers {
        flag("viewer", v.clone());
    }
    if args.mode == ModeArg::Client {
        flag("mode", "client".into());
    }
    if args.insecure {
        cmd.arg("--insecure");
    }
    if args.moving {
        cmd.arg("--moving");
    }
    if args.evening {
        cmd.arg("--evening");
    }
    if args.sync {
        cmd.arg("--sync");
    }
    cmd.args(extra);
    Ok(cmd.spawn()?)
}

/// A child process that is killed (and reaped) when dropped: none outlives a failed room.
pub(crate) struct Reaped(pub(crate) Child);

impl Drop for Reaped {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Sets its flag when dropped.
struct Stop<'a>(&'a AtomicBool);

impl Drop for Stop<'_> {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

/// The room's clock as the observer sees it fused: one past the latest frame whose tracks
/// arrived (not the wall's, which a slow start of the sensors would shift).
struct Fused<'a> {
    /// Set by [`observe`].
    next: &'a AtomicU64,
    /// Frames per simulated second.
    fps: f64,
    /// Simulated seconds per wall second.
    pace: f64,
    /// The longest to wait for a time to be reached.
    wait: Duration,
}

/// Kills `child` once the fusion node has published the tracks of simulated time `at` and puts
/// `respawn()` in its place `gone` simulated seconds later.
///
/// # Errors
/// The room not reaching `at` within the clock's wait (the fusion node stalled or ended
/// first), or a process that cannot be killed or started.
fn kill_and_restart(
    child: &mut Child,
    name: &str,
    (at, gone): (f64, f64),
    clock: &Fused<'_>,
    respawn: impl FnOnce() -> Result<Child>,
) -> Result<()> {
    let frame = (at * clock.fps).round() as u64;
    let start = std::time::Instant::now();
    while clock.next.load(Ordering::Relaxed) < frame {
        if start.elapsed() > clock.wait {
            bail!("the room's tracks did not reach {at} s (frame {frame}) within {} s", clock.wait.as_secs());
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill()?;
    child.wait()?;
    println!(
        "{name} killed at {at} s (the tracks of frame {} published)",
        clock.next.load(Ordering::Relaxed).max(1) - 1
    );
    std::thread::sleep(Duration::from_secs_f64(gone / clock.pace));
    *child = respawn()?;
    Ok(())
}

/// What an observer of the room received.
#[derive(Debug, Default)]
struct Observed {
    /// The last version of each frame's tracks.
    tracks: BTreeMap<u64, Vec<Track>>,
    /// The alerts, the first copy of each.
    alerts: BTreeMap<AlertId, Alert>,
    /// Copies of an alert already received (repeats, dropped).
    repeats: usize,
}

/// Keeps in `kept` the alerts of `events` not already there (by their identity), counting the
/// others in `repeats`; returns those it kept, in order.
fn first_copies(kept: &mut BTreeMap<AlertId, Alert>, events: Vec<Alert>, repeats: &mut usize) -> Vec<Alert> {
    let mut new = Vec::new();
    for a in events {
        if let std::collections::btree_map::Entry::Vacant(v) = kept.entry(a.id) {
            v.insert(a.clone());
            new.push(a);
        } else {
            *repeats += 1;
        }
    }
    new
}

/// A line for an alert as it arrives.
fn alert_line(a: &Alert) -> String {
    let e = &a.event;
    let who = match e.person {
        imss_core::Identity::Tag(t) => format!("tag {}", t.0),
        imss_core::Identity::Label(l) => format!("track {l}"),
    };
    let zone = e.zone.as_ref().map_or(String::new(), |z| format!(" ({z})"));
    let private = if e.evidence.private { ", in a privacy zone: RFID only" } else { "" };
    format!(
        "event {}: {who} at ({:.1}, {:.1}) m{zone}, from {:.1} s, reported {:.1} s, confidence {:.2}{private}",
        e.kind.name(),
        e.place[0],
        e.place[1],
        e.start,
        e.reported,
        e.confidence
    )
}

/// Records the tracks and the events the fusion node publishes until `stop`, printing each
/// event as it first arrives; `fused` is one past the latest frame whose tracks arrived.
fn observe(bus: &ZenohBus, fps: f64, stop: &AtomicBool, fused: &AtomicU64) -> Result<Observed> {
    let mut seen = Observed::default();
    while !stop.load(Ordering::Relaxed) {
        if let Some((_, bytes)) = bus.recv(Duration::from_millis(20))? {
            match decode(&bytes, fps).map(|e| (e.frame, e.body)) {
                Ok((frame, Body::Tracks { tracks })) => {
                    fused.fetch_max(frame + 1, Ordering::Relaxed);
                    seen.tracks.insert(frame, tracks);
                }
                Ok((_, Body::Events { events })) => {
                    for a in first_copies(&mut seen.alerts, events, &mut seen.repeats) {
                        println!("{}", alert_line(&a));
                    }
                }
                _ => {}
            }
        }
    }
    Ok(seen)
}

fn all(args: &Args) -> Result<bool> {
    let s = scenario(args)?;
    let system = System::new(s.clone())?;
    let keys = Keys::new(&args.room)?;
    let out = out_path(args);
    let mut secured;
    let args = if args.secure && args.tls.is_none() {
        let dir = out.parent().unwrap_or(std::path::Path::new(".")).join("certs");
        write_room_certificates(&dir, &policy(args, &system)?, &[])?;
        println!("throwaway certificates in {}", dir.display());
        secured = args.clone();
        secured.tls = Some(dir);
        &secured
    } else {
        args
    };
    let checkpoint = out.with_extension("checkpoint.jsonl");
    for f in [&out, &checkpoint] {
        let _ = std::fs::remove_file(f);
    }
    let fusion_args = [format!("--out={}", out.display()), format!("--checkpoint={}", checkpoint.display())];
    let mut fusion = Reaped(spawn(args, &["fusion"], &fusion_args)?);
    let observer = ZenohBus::open(
        &session(args, &keys, Some(&system), &security::Role::Viewer(OBSERVER.into()), false)?.check()?,
        &[keys.tracks(), keys.events(), keys.sensor(NodeId::Fusion)],
    )?;
    // Up to 30 s for the fusion node's heartbeat, unless it exits first.
    let mut heard = Err(anyhow::anyhow!("no fusion node heard within 30 s"));
    for _ in 0..30 {
        if let Some(status) = fusion.0.try_wait()? {
            bail!("the fusion node exited before the room started ({status})");
        }
        if let Ok(frame) = await_fusion(&observer, &keys, Duration::from_secs(1)) {
            heard = Ok(frame);
            break;
        }
    }
    heard?;
    let stop = AtomicBool::new(false);
    let fused = AtomicU64::new(0);
    let clock = Fused {
        next: &fused,
        fps: s.frame_rate,
        pace: args.pace,
        // However slow the room, a kill's time is reached within the run's length at its pace
        // and a minute more.
        wait: Duration::try_from_secs_f64(60.0 + s.duration / args.pace).unwrap_or(Duration::MAX),
    };
    let pairs = if args.moving { s.moving.pairs } else { system.views().len() };
    // The snapshot the restarted fusion node resumes from.
    let mut at_kill = None;
    let (seen, run) = std::thread::scope(|scope| {
        let watcher = scope.spawn(|| observe(&observer, s.frame_rate, &stop, &fused));
        // The observer stops however this thread leaves the scope, a panic included.
        let _stop = Stop(&stop);
        let run = (|| -> Result<()> {
            let mut sensors: Vec<(String, Reaped)> = Vec::new();
            for n in 0..pairs {
                sensors.push((format!("camera {n}"), Reaped(spawn(args, &["camera", &format!("--pair={n}")], &[])?)));
            }
            sensors.push(("rfid".into(), Reaped(spawn(args, &["rfid"], &[])?)));
            if let Some(at) = args.kill_at {
                // Camera 0 dies at `at` (simulated) and comes back `kill_for` later.
                let back = ((at + args.kill_for) * s.frame_rate) as u64;
                kill_and_restart(&mut sensors[0].1.0, "camera 0", (at, args.kill_for), &clock, || {
                    spawn(args, &["camera", "--pair=0"], &[format!("--from={back}")])
                })?;
                println!("camera 0 restarted from frame {back}");
            }
            if let Some(at) = args.kill_fusion_at {
                // The fusion node dies at `at` and is restarted from its checkpoint.
                kill_and_restart(&mut fusion.0, "fusion node", (at, args.kill_fusion_for), &clock, || {
                    at_kill = imss_net::Checkpoint::read(&checkpoint)?.snapshot;
                    spawn(args, &["fusion"], &fusion_args)
                })?;
                println!("fusion node restarted from {}", checkpoint.display());
            }
            for (name, mut child) in sensors {
                if !child.0.wait()?.success() {
                    bail!("the {name} node failed");
                }
            }
            if !fusion.0.wait()?.success() {
                bail!("the fusion node failed");
            }
            Ok(())
        })();
        drop(_stop);
        (watcher.join().map_err(|_| anyhow::anyhow!("the observer panicked")), run)
    });
    run?;
    let Observed { tracks: seen, alerts, repeats } = seen??;
    let report: FusionReport = serde_json::from_str(&std::fs::read_to_string(&out)?)?;
    // The last fusion process's report from its first frame; before it, what was published.
    let first = report.first as usize;
    let mut tracks: Vec<Vec<Track>> = (0..first as u64).map(|k| seen.get(&k).cloned().unwrap_or_default()).collect();
    let unseen = (0..first as u64).filter(|k| !seen.contains_key(k)).count();
    // The killed process may not have got its last frames' tracks onto the wire (a publish is
    // queued, not delivered, when it returns); any earlier frame unseen is a fault.
    let unseen_early = (0..first.saturating_sub(10) as u64).filter(|k| !seen.contains_key(k)).count();
    tracks.extend(report.tracks.iter().cloned());
    let local = if args.moving {
        system.run_moving(Dithering::Off)?.score
    } else {
        system.track(&system.simulate(Dithering::Off)?, Mode::Fused)?
    };
    let (local, local_events) = (local.tracks, local.events);
    let differ = imss_net::loopback::differing(&tracks, &local);
    let twice = imss_net::loopback::duplicated(&tracks);
    // After a fusion restart, labels the snapshot it resumed from neither held nor could issue.
    let foreign = at_kill.as_ref().map_or(0, |snapshot| imss_net::loopback::foreign_to(snapshot, &tracks, first));
    let lossless = args.drop == 0.0
        && args.reorder == 0.0
        && args.duplicate == 0.0
        && args.kill_at.is_none()
        && args.kill_fusion_at.is_none();
    println!(
        "all: {} frames fused ({} by the last fusion process, {} before it of which {} not observed), {} differ from the in-process run{}, {} with a label twice, {} labels the checkpoint could not give, {} rail commands",
        tracks.len(),
        report.tracks.len(),
        first,
        unseen,
        differ,
        if lossless { " (must be 0: nothing was lost)" } else { "" },
        twice,
        foreign,
        report.rail.len()
    );
    let killed_fusion_ok = args.kill_fusion_at.is_none() || (at_kill.is_some() && foreign == 0);
    // The events: with nothing lost they are the in-process run's, each once. After a fusion
    // restart (the sensors' messages of the time it was down are lost, so an event may come
    // later, or a new one) each is still there once, and none twice
    // (`imss_net::loopback::events_against`).
    let observed: Vec<&imss_system::Event> = alerts.values().map(|a| &a.event).collect();
    let sensors_whole = args.drop == 0.0 && args.reorder == 0.0 && args.duplicate == 0.0 && args.kill_at.is_none();
    let restart = args.kill_fusion_at.map(|_| first as f64 / s.frame_rate);
    let events = imss_net::loopback::events_against(&observed, &local_events, lossless, restart);
    let events_ok = !sensors_whole || events.whole();
    println!(
        "all: {} events observed ({} repeats dropped by their identity), {} of the in-process run's {} {}, {} new after the fusion restart, {} other{}",
        observed.len(),
        repeats,
        events.matched,
        events.local,
        if lossless { "identical" } else { "of the same kind and person, in their matching window" },
        events.new,
        events.stray,
        if sensors_whole {
            " (must be all of the in-process run's, and no other but new ones after a fusion restart)"
        } else {
            ""
        },
    );
    Ok(!(lossless && differ > 0)
        && tracks.len() == local.len()
        && twice == 0
        && unseen_early == 0
        && killed_fusion_ok
        && events_ok)
}

fn load(args: &Args, rooms: usize) -> Result<bool> {
    use imss_core::stats::quantile;
    use imss_net::loopback::{NetPlan, room_over_zenoh};
    if rooms == 0 {
        bail!("--rooms must be at least 1");
    }
    let system = System::new(scenario(args)?)?;
    let streams = system.simulate(Dithering::Off)?;
    let detections: usize = streams.frames.iter().flat_map(|f| f.vision.iter().flatten()).map(Vec::len).sum::<usize>()
        + streams.frames.iter().filter_map(|f| f.rfid.as_ref()).map(Vec::len).sum::<usize>();
    let faults = Faults { drop: args.drop, reorder: args.reorder, duplicate: args.duplicate, seed: 2011 };
    let plan = NetPlan {
        faults,
        pace: args.pace,
        kill: None,
        stale_after: args.stale.max(2.0),
        fusion_kill: None,
        moving: args.moving,
        forget: false,
        secure: args.secure,
        tracks: args.delivery(),
    };
    let start = std::time::Instant::now();
    let runs = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..rooms)
            .map(|r| {
                let (system, streams) = (&system, &streams);
                scope.spawn(move || room_over_zenoh(system, streams, &format!("load-{r}"), plan))
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic)))
            .collect::<imss_net::Result<Vec<_>>>()
    })?;
    let wall = start.elapsed().as_secs_f64();
    let latency: Vec<f64> = runs.iter().flat_map(|r| r.fusion.latency.iter().copied()).collect();
    let q = |p: f64| quantile(&latency, p).unwrap_or(f64::NAN);
    // Without each room's first seconds (its sessions' start, on a loaded machine).
    let warm = (building::WARM_UP * system.scenario().frame_rate) as usize;
    let steady: Vec<f64> =
        runs.iter().flat_map(|r| r.fusion.latency.get(warm..).unwrap_or_default().iter().copied()).collect();
    let steady_p99 = quantile(&steady, 0.99).unwrap_or(f64::NAN);
    let fused: f64 = runs.iter().map(|r| r.fusion.seconds).fold(0.0, f64::max);
    println!(
        "{rooms} room(s), pace {}: {} detections per room; {:.0} detections/s sustained over {:.2} s (wall {:.2} s); latency p50 {:.2} ms, p99 {:.2} ms ({:.2} ms after each room's first {} s)",
        args.pace,
        detections,
        (detections * rooms) as f64 / fused,
        fused,
        wall,
        1e3 * q(0.5),
        1e3 * q(0.99),
        1e3 * steady_p99,
        building::WARM_UP
    );
    Ok(runs.iter().all(|r| r.fusion.tracks.len() == streams.frames.len()))
}
