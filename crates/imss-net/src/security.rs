//! Closed to strangers: who a node is (its certificate), and what each may publish and receive
//! (the room's access control).
//!
//! The positions of a care home's residents are health data and the rail moves cameras, so a
//! room that is reachable beyond loopback runs with
//!
//! - **mutual TLS** on every link (Zenoh's TLS transport, rustls): each node presents a
//!   certificate signed by the building's CA and accepts only peers that do; the certificate's
//!   common name is the node's [`Role`] in its room, e.g. `imss.room-1.camera.0`;
//! - **access control** (Zenoh's `access_control`, default deny) from the room's [`Policy`]:
//!   camera `n` may publish only `imss/<room>/camera/n`, the RFID node only
//!   `imss/<room>/rfid/0`, the fusion node only its heartbeat, the tracks, the events and the
//!   rail commands; tracks and events go only to viewers, heartbeats and rail commands only to
//!   the sensors;
//!   everything else is refused. Every node of the room applies the same policy to what its
//!   peers send it and what it sends them; the one that listens (the fusion node, or a router)
//!   is where it matters.
//!
//! The fusion node also refuses a message whose `node` field is not the node its key belongs
//! to ([`crate::FusionCore::receive_on`]): with the policy binding a certificate to its key, a
//! camera cannot speak for another.
//!
//! A building ([`Building`]) has one CA for all its rooms, a router per floor and viewers of
//! the whole building, named in every room's policy; its routers and viewers enforce the union
//! of the rooms' access control, written as a Zenoh configuration file by
//! [`write_building_certificates`].
//!
//! [`BusParams::check`](crate::BusParams::check) refuses an endpoint beyond loopback without
//! both, unless the operator says `insecure`. [`write_room_certificates`] makes a throwaway CA
//! and the room's node certificates for development and tests; production uses the operator's
//! own CA (see `docs/security.md`).
//!
//! # Example
//! ```
//! use imss_net::{Keys, Policy, Role};
//! let keys = Keys::new("room-1")?;
//! assert_eq!(Role::Camera(0).common_name(&keys), "imss.room-1.camera.0");
//! let acl = Policy::new(&keys, 2, &["nurses"])?.access_control();
//! assert_eq!(acl["default_permission"], "deny");
//! # Ok::<(), imss_net::Error>(())
//! ```

use std::path::{Path, PathBuf};

use rcgen::{
    BasicConstraints, CertificateParams, CertifiedIssuer, DistinguishedName, DnType, ExtendedKeyUsagePurpose, IsCa,
    KeyPair, KeyUsagePurpose,
};
use serde_json::{Value, json};

use crate::error::{Error, Result};
use crate::msg::{Keys, NodeId, plain_name};

/// What a certificate says its holder is, in one room.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Role {
    /// Camera pair `n`.
    Camera(u32),
    /// The RFID node.
    Rfid,
    /// The fusion node.
    Fusion,
    /// A Zenoh router that carries the room's messages (a floor's router): trusted to forward
    /// everything of the room, and the place where the policy is enforced for the nodes that
    /// connect to it.
    Router,
    /// A viewer (a carers' dashboard, the building's monitor) of this name: it may receive the
    /// tracks and publish nothing.
    Viewer(String),
}

impl Role {
    /// The certificate common name of this role in `keys`' room: `imss.<room>.camera.<n>`,
    /// `imss.<room>.rfid`, `imss.<room>.fusion`, `imss.<room>.router`,
    /// `imss.<room>.viewer.<name>`.
    pub fn common_name(&self, keys: &Keys) -> String {
        let room = &keys.room;
        match self {
            Self::Camera(n) => format!("imss.{room}.camera.{n}"),
            Self::Rfid => format!("imss.{room}.rfid"),
            Self::Fusion => format!("imss.{room}.fusion"),
            Self::Router => format!("imss.{room}.router"),
            Self::Viewer(name) => format!("imss.{room}.viewer.{name}"),
        }
    }

    /// The role of a node.
    pub fn of(node: NodeId) -> Self {
        match node {
            NodeId::Camera(n) => Self::Camera(n),
            NodeId::Rfid => Self::Rfid,
            NodeId::Fusion => Self::Fusion,
        }
    }
}

/// A node's TLS files (PEM): the CA that signs every node of the building, and the node's own
/// certificate and private key.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TlsFiles {
    /// The CA certificate every peer must be signed by.
    pub ca: PathBuf,
    /// This node's certificate (presented both when listening and when connecting).
    pub certificate: PathBuf,
    /// This node's private key.
    pub private_key: PathBuf,
}

impl TlsFiles {
    /// The files of `role` in a folder laid out as [`write_room_certificates`] writes it:
    /// `ca.pem`, `<common name>.pem`, `<common name>.key`.
    pub fn in_folder(dir: &Path, keys: &Keys, role: &Role) -> Self {
        Self::named(dir, &role.common_name(keys))
    }

    /// The files of the certificate named `common_name` (a room's node, or a building's router
    /// or viewer: [`Building::router`], [`Building::viewer`]) in a folder laid out as
    /// [`write_room_certificates`] and [`write_building_certificates`] write it.
    pub fn named(dir: &Path, common_name: &str) -> Self {
        Self {
            ca: dir.join("ca.pem"),
            certificate: dir.join(format!("{common_name}.pem")),
            private_key: dir.join(format!("{common_name}.key")),
        }
    }

    /// Checks that the three files exist.
    ///
    /// # Errors
    /// [`Error::Config`] naming the missing file.
    pub fn check_present(&self) -> Result<()> {
        for (field, p) in
            [("tls.ca", &self.ca), ("tls.certificate", &self.certificate), ("tls.private_key", &self.private_key)]
        {
            if !p.is_file() {
                return Err(Error::Config { field, reason: format!("{} is not a file", p.display()) });
            }
        }
        Ok(())
    }
}

/// A room's access control: who may publish and receive what.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Policy {
    keys: Keys,
    cameras: u32,
    viewers: Vec<String>,
    /// Common names from outside the room trusted as its routers and its viewers (a
    /// building's: [`Building::new`]).
    outside: Outside,
}

/// The common names from outside a room that its policy trusts.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
struct Outside {
    routers: Vec<String>,
    viewers: Vec<String>,
}

impl Policy {
    /// The policy of `keys`' room with camera pairs `0..cameras` and the named viewers.
    ///
    /// # Errors
    /// [`Error::Config`] for a viewer name that is not a plain name (letters, digits, `-`,
    /// `_`) or is given twice.
    pub fn new(keys: &Keys, cameras: u32, viewers: &[&str]) -> Result<Self> {
        for (i, v) in viewers.iter().enumerate() {
            if !plain_name(v) {
                return Err(Error::Config { field: "viewers", reason: format!("`{v}` is not a plain name") });
            }
            if viewers[..i].contains(v) {
                return Err(Error::Config { field: "viewers", reason: format!("`{v}` is given twice") });
            }
        }
        Ok(Self {
            keys: keys.clone(),
            cameras,
            viewers: viewers.iter().map(|v| (*v).to_owned()).collect(),
            outside: Outside::default(),
        })
    }

    /// The room.
    pub fn keys(&self) -> &Keys {
        &self.keys
    }

    /// The roles the policy names.
    pub fn roles(&self) -> Vec<Role> {
        let mut out: Vec<Role> = (0..self.cameras).map(Role::Camera).collect();
        out.extend([Role::Rfid, Role::Fusion, Role::Router]);
        out.extend(self.viewers.iter().cloned().map(Role::Viewer));
        out
    }

    /// Zenoh's `access_control` section for this room (default deny):
    ///
    /// | subject | it may send (what others accept from it) | it is sent (what others give it) |
    /// | --- | --- | --- |
    /// | camera `n` | `imss/<room>/camera/n` | the fusion heartbeat, rail commands |
    /// | RFID | `imss/<room>/rfid/0` | the fusion heartbeat |
    /// | fusion | heartbeat, tracks, events, rail commands | camera and RFID messages |
    /// | viewer | nothing | tracks, events, the fusion heartbeat |
    /// | router | everything of the room | everything of the room |
    ///
    /// and every subject may declare subscriptions within `imss/<room>/**` (which reveals only
    /// what it asks for, and gets it only where the table allows). In a [`Building`], the
    /// building's floor routers are routers of the room and its viewers viewers of the room.
    pub fn access_control(&self) -> Value {
        let mut acl = Sections::default();
        self.sections("", &mut acl);
        acl.into_json()
    }

    /// Appends this room's rules, subjects and policies to `acl`, their ids prefixed by
    /// `prefix` (so that several rooms' sections can stand in one `access_control`).
    fn sections(&self, prefix: &str, acl: &mut Sections) {
        let k = &self.keys;
        let cn = |r: &Role| r.common_name(k);
        let id = |s: &str| format!("{prefix}{s}");
        let heartbeat = k.sensor(NodeId::Fusion);
        let mut rule = |name: &str, messages: Value, flows: Value, key_exprs: Value| {
            acl.rules.push(json!({
                "id": id(name), "messages": messages, "flows": flows, "permission": "allow", "key_exprs": key_exprs,
            }));
        };
        let room = format!("imss/{}/**", k.room);
        rule("declare", json!(["declare_subscriber"]), json!(["ingress", "egress"]), json!([room]));
        rule("rfid-sends", json!(["put"]), json!(["ingress"]), json!([k.sensor(NodeId::Rfid)]));
        rule("fusion-sends", json!(["put"]), json!(["ingress"]), json!([heartbeat, k.tracks(), k.events(), k.rail()]));
        rule(
            "to-fusion",
            json!(["put"]),
            json!(["egress"]),
            json!([format!("imss/{}/camera/*", k.room), k.sensor(NodeId::Rfid)]),
        );
        rule("to-cameras", json!(["put"]), json!(["egress"]), json!([heartbeat, k.rail()]));
        rule("to-rfid", json!(["put"]), json!(["egress"]), json!([heartbeat]));
        rule("forward", json!(["put"]), json!(["ingress", "egress"]), json!([room]));
        for n in 0..self.cameras {
            rule(
                &format!("camera-{n}-sends"),
                json!(["put"]),
                json!(["ingress"]),
                json!([k.sensor(NodeId::Camera(n))]),
            );
        }
        let viewers: Vec<String> =
            self.viewers.iter().map(|v| cn(&Role::Viewer(v.clone()))).chain(self.outside.viewers.clone()).collect();
        if !viewers.is_empty() {
            rule("to-viewers", json!(["put"]), json!(["egress"]), json!([k.tracks(), k.events(), heartbeat]));
        }
        let mut routers = vec![cn(&Role::Router)];
        routers.extend(self.outside.routers.iter().cloned());
        let mut subject = |name: &str, names: Vec<String>, rules: &[String]| {
            acl.subjects.push(json!({"id": id(name), "cert_common_names": names}));
            let rules: Vec<String> = rules.iter().map(|r| id(r)).collect();
            acl.policies.push(json!({"id": id(name), "rules": rules, "subjects": [id(name)]}));
        };
        let rules = |r: &[&str]| -> Vec<String> { r.iter().map(|s| (*s).to_owned()).collect() };
        subject("rfid", vec![cn(&Role::Rfid)], &rules(&["declare", "rfid-sends", "to-rfid"]));
        subject("fusion", vec![cn(&Role::Fusion)], &rules(&["declare", "fusion-sends", "to-fusion"]));
        subject("router", routers, &rules(&["declare", "forward"]));
        for n in 0..self.cameras {
            let name = format!("camera-{n}");
            let sends = format!("{name}-sends");
            subject(&name, vec![cn(&Role::Camera(n))], &rules(&["declare", &sends, "to-cameras"]));
        }
        if !viewers.is_empty() {
            subject("viewers", viewers, &rules(&["declare", "to-viewers"]));
        }
    }
}

/// The three lists of an `access_control` section.
#[derive(Default)]
struct Sections {
    rules: Vec<Value>,
    subjects: Vec<Value>,
    policies: Vec<Value>,
}

impl Sections {
    fn into_json(self) -> Value {
        json!({
            "enabled": true,
            "default_permission": "deny",
            "rules": self.rules,
            "subjects": self.subjects,
            "policies": self.policies,
        })
    }
}

fn tls_error(e: rcgen::Error) -> Error {
    Error::Config { field: "certificates", reason: e.to_string() }
}

/// A throwaway certificate authority.
pub struct DevCa {
    issuer: CertifiedIssuer<'static, KeyPair>,
}

impl DevCa {
    /// A new CA named `name` (valid from 2020 to 2100: a throwaway CA for development and
    /// tests, never for a building).
    ///
    /// # Errors
    /// A key or certificate that cannot be made.
    pub fn new(name: &str) -> Result<Self> {
        let mut params = CertificateParams::default();
        params.distinguished_name = DistinguishedName::new();
        params.distinguished_name.push(DnType::CommonName, name);
        params.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
        params.key_usages =
            vec![KeyUsagePurpose::KeyCertSign, KeyUsagePurpose::CrlSign, KeyUsagePurpose::DigitalSignature];
        validity(&mut params);
        let issuer =
            CertifiedIssuer::self_signed(params, KeyPair::generate().map_err(tls_error)?).map_err(tls_error)?;
        Ok(Self { issuer })
    }

    /// The CA's certificate (PEM).
    pub fn certificate_pem(&self) -> String {
        self.issuer.pem()
    }

    /// A node certificate for `common_name`, valid for the host names and addresses in
    /// `hosts` (`localhost` and `127.0.0.1` are always included), for both TLS server and
    /// client use. Returns the certificate and the private key (PEM).
    ///
    /// # Errors
    /// A host name that is not a valid DNS name; a key or certificate that cannot be made.
    pub fn issue(&self, common_name: &str, hosts: &[String]) -> Result<(String, String)> {
        let mut names = vec!["localhost".to_owned(), "127.0.0.1".to_owned()];
        names.extend(hosts.iter().filter(|h| !names.contains(h)).cloned().collect::<Vec<_>>());
        let mut params = CertificateParams::new(names).map_err(tls_error)?;
        params.distinguished_name = DistinguishedName::new();
        params.distinguished_name.push(DnType::CommonName, common_name);
        params.key_usages = vec![KeyUsagePurpose::DigitalSignature, KeyUsagePurpose::KeyEncipherment];
        params.extended_key_usages = vec![ExtendedKeyUsagePurpose::ServerAuth, ExtendedKeyUsagePurpose::ClientAuth];
        validity(&mut params);
        let key = KeyPair::generate().map_err(tls_error)?;
        let cert = params.signed_by(&key, &self.issuer).map_err(tls_error)?;
        Ok((cert.pem(), key.serialize_pem()))
    }
}

fn validity(params: &mut CertificateParams) {
    params.not_before = rcgen::date_time_ymd(2020, 1, 1);
    params.not_after = rcgen::date_time_ymd(2100, 1, 1);
}

/// A building's trust: its rooms under one CA, a Zenoh router per floor that carries every
/// room's messages, and viewers of the whole building (the carers' monitor).
///
/// Every room's policy names the floor routers as its routers and the building's viewers as
/// its viewers ([`Building::rooms`]); a floor router, and a viewer, enforce the union of the
/// rooms' policies ([`Building::access_control`]), so that camera `n` of room A may still
/// publish only `imss/A/camera/n` wherever it connects, and no room's certificate reaches
/// another room's keys.
///
/// ```
/// use imss_net::{Building, Keys, Policy};
/// let rooms = ["f0-r0", "f1-r0"].map(|r| Policy::new(&Keys::new(r).unwrap(), 2, &[]).unwrap());
/// let building = Building::new("home", 2, &["monitor"], rooms.to_vec())?;
/// assert_eq!(building.router(1), "imss.home.router.floor-1");
/// assert_eq!(building.viewer("monitor"), "imss.home.viewer.monitor");
/// let acl = building.access_control();
/// assert_eq!(acl["default_permission"], "deny");
/// assert!(acl["subjects"].as_array().unwrap().iter().any(|s| s["id"] == "f1-r0/camera-1"));
/// # Ok::<(), imss_net::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Building {
    name: String,
    floors: u32,
    viewers: Vec<String>,
    rooms: Vec<Policy>,
}

impl Building {
    /// The building `name` with `floors` floors (a router each), the named building-wide
    /// viewers, and its rooms (each room's policy then also trusts the floor routers and the
    /// building's viewers).
    ///
    /// # Errors
    /// [`Error::Config`] naming the field: a name or viewer that is not a plain name (letters,
    /// digits, `-`, `_`), a viewer given twice, no floors or no rooms, a room given twice or
    /// named as the building.
    pub fn new(name: &str, floors: u32, viewers: &[&str], rooms: Vec<Policy>) -> Result<Self> {
        if !plain_name(name) {
            return Err(Error::Config { field: "building", reason: format!("`{name}` is not a plain name") });
        }
        if floors == 0 {
            return Err(Error::Config { field: "floors", reason: "a building has at least one floor".into() });
        }
        if rooms.is_empty() {
            return Err(Error::Config { field: "rooms", reason: "a building has at least one room".into() });
        }
        // The same checks as a room's viewers.
        Policy::new(&Keys::new(name)?, 0, viewers)?;
        for (i, r) in rooms.iter().enumerate() {
            let room = &r.keys.room;
            if room == name {
                return Err(Error::Config {
                    field: "rooms",
                    reason: format!("room `{room}` has the building's name: their viewers' names would be the same"),
                });
            }
            if rooms[..i].iter().any(|o| o.keys.room == *room) {
                return Err(Error::Config { field: "rooms", reason: format!("room `{room}` is given twice") });
            }
        }
        let mut b =
            Self { name: name.to_owned(), floors, viewers: viewers.iter().map(|v| (*v).to_owned()).collect(), rooms };
        let outside = Outside {
            routers: (0..floors).map(|f| b.router(f)).collect(),
            viewers: b.viewers.iter().map(|v| b.viewer(v)).collect(),
        };
        for r in &mut b.rooms {
            r.outside = outside.clone();
        }
        Ok(b)
    }

    /// The common name of floor `floor`'s router: `imss.<building>.router.floor-<floor>`.
    pub fn router(&self, floor: u32) -> String {
        format!("imss.{}.router.floor-{floor}", self.name)
    }

    /// The common name of the building's viewer `name`: `imss.<building>.viewer.<name>`.
    pub fn viewer(&self, name: &str) -> String {
        format!("imss.{}.viewer.{name}", self.name)
    }

    /// The rooms' policies, each trusting the building's routers and viewers.
    pub fn rooms(&self) -> &[Policy] {
        &self.rooms
    }

    /// The common names of every certificate of the building: each room's nodes, routers and
    /// viewers ([`Policy::roles`]), the floor routers, the building's viewers.
    pub fn common_names(&self) -> Vec<String> {
        let mut out: Vec<String> =
            self.rooms.iter().flat_map(|p| p.roles().into_iter().map(|r| r.common_name(&p.keys))).collect();
        out.extend((0..self.floors).map(|f| self.router(f)));
        out.extend(self.viewers.iter().map(|v| self.viewer(v)));
        out
    }

    /// Zenoh's `access_control` section for a floor router or a viewer of the building: the
    /// union of the rooms' sections ([`Policy::access_control`]), each id prefixed by its room
    /// (`<room>/<id>`). A peer that matches several subjects (a floor router, a building
    /// viewer: one per room) may do what any of them allows.
    pub fn access_control(&self) -> Value {
        let mut acl = Sections::default();
        for r in &self.rooms {
            r.sections(&format!("{}/", r.keys.room), &mut acl);
        }
        acl.into_json()
    }
}

/// Writes a throwaway CA (`ca.pem`, and its key `ca.key`) and a certificate and key for every
/// role of `policy` into `dir` (created if needed), laid out for [`TlsFiles::in_folder`].
/// `hosts` are the host names or addresses the nodes are reached at, beyond loopback. Returns
/// the files written.
///
/// For development and tests: the CA's key sits next to the certificates. Production uses the
/// operator's CA (see `docs/security.md`).
///
/// # Errors
/// A folder or file that cannot be written; an invalid host name.
pub fn write_room_certificates(dir: &Path, policy: &Policy, hosts: &[String]) -> Result<Vec<PathBuf>> {
    let names = policy.roles().iter().map(|r| r.common_name(&policy.keys)).collect::<Vec<_>>();
    write_certificates(dir, &format!("imss {} development CA", policy.keys.room), &names, hosts)
}

/// The Zenoh configuration file (JSON5) that [`write_building_certificates`] writes beside the
/// certificates: the building's access control, for its floor routers, its viewers and its
/// rooms' nodes (`--zenoh-config`).
pub const BUILDING_ACCESS: &str = "access.json5";

/// Writes one throwaway CA for the whole building (`ca.pem`, `ca.key`), a certificate and key
/// for every common name of [`Building::common_names`] into `dir` (created if needed), laid
/// out for [`TlsFiles::named`], and the building's access control as a Zenoh configuration
/// file, [`BUILDING_ACCESS`] (`{"access_control": …}`). `hosts` are the host names or
/// addresses the nodes and routers are reached at, beyond loopback. Returns the files written.
///
/// For development and tests, as [`write_room_certificates`].
///
/// # Errors
/// A folder or file that cannot be written; an invalid host name.
pub fn write_building_certificates(dir: &Path, building: &Building, hosts: &[String]) -> Result<Vec<PathBuf>> {
    let mut written =
        write_certificates(dir, &format!("imss {} development CA", building.name), &building.common_names(), hosts)?;
    let path = dir.join(BUILDING_ACCESS);
    let text = serde_json::to_string_pretty(&json!({ "access_control": building.access_control() }))
        .map_err(|e| Error::Config { field: "access_control", reason: e.to_string() })?;
    std::fs::write(&path, text)?;
    written.push(path);
    Ok(written)
}

/// A new CA named `ca_name` and a certificate per common name, into `dir`.
fn write_certificates(dir: &Path, ca_name: &str, names: &[String], hosts: &[String]) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let ca = DevCa::new(ca_name)?;
    let mut written = Vec::new();
    let mut write = |name: String, text: String| -> Result<()> {
        let path = dir.join(name);
        std::fs::write(&path, text)?;
        written.push(path);
        Ok(())
    };
    write("ca.pem".into(), ca.certificate_pem())?;
    write("ca.key".into(), ca.issuer.key().serialize_pem())?;
    for stem in names {
        let (cert, key) = ca.issue(stem, hosts)?;
        write(format!("{stem}.pem"), cert)?;
        write(format!("{stem}.key"), key)?;
    }
    Ok(written)
}
