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
//!   `imss/<room>/rfid/0`, the fusion node only its heartbeat, the tracks and the rail
//!   commands; tracks go only to viewers, heartbeats and rail commands only to the sensors;
//!   everything else is refused. Every node of the room applies the same policy to what its
//!   peers send it and what it sends them; the one that listens (the fusion node, or a router)
//!   is where it matters.
//!
//! The fusion node also refuses a message whose `node` field is not the node its key belongs
//! to ([`crate::FusionCore::receive_on`]): with the policy binding a certificate to its key, a
//! camera cannot speak for another.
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
        let stem = role.common_name(keys);
        Self {
            ca: dir.join("ca.pem"),
            certificate: dir.join(format!("{stem}.pem")),
            private_key: dir.join(format!("{stem}.key")),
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
        Ok(Self { keys: keys.clone(), cameras, viewers: viewers.iter().map(|v| (*v).to_owned()).collect() })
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
    /// | fusion | heartbeat, tracks, rail commands | camera and RFID messages |
    /// | viewer | nothing | tracks, the fusion heartbeat |
    /// | router | everything of the room | everything of the room |
    ///
    /// and every subject may declare subscriptions within `imss/<room>/**` (which reveals only
    /// what it asks for, and gets it only where the table allows).
    pub fn access_control(&self) -> Value {
        let k = &self.keys;
        let cn = |r: &Role| r.common_name(k);
        let heartbeat = k.sensor(NodeId::Fusion);
        let mut rules = vec![
            rule(
                "declare",
                json!(["declare_subscriber"]),
                json!(["ingress", "egress"]),
                json!([format!("imss/{}/**", k.room)]),
            ),
            rule("rfid-sends", json!(["put"]), json!(["ingress"]), json!([k.sensor(NodeId::Rfid)])),
            rule("fusion-sends", json!(["put"]), json!(["ingress"]), json!([heartbeat, k.tracks(), k.rail()])),
            rule(
                "to-fusion",
                json!(["put"]),
                json!(["egress"]),
                json!([format!("imss/{}/camera/*", k.room), k.sensor(NodeId::Rfid)]),
            ),
            rule("to-cameras", json!(["put"]), json!(["egress"]), json!([heartbeat, k.rail()])),
            rule("to-rfid", json!(["put"]), json!(["egress"]), json!([heartbeat])),
            rule("forward", json!(["put"]), json!(["ingress", "egress"]), json!([format!("imss/{}/**", k.room)])),
        ];
        let mut subjects = vec![
            json!({"id": "rfid", "cert_common_names": [cn(&Role::Rfid)]}),
            json!({"id": "fusion", "cert_common_names": [cn(&Role::Fusion)]}),
            json!({"id": "router", "cert_common_names": [cn(&Role::Router)]}),
        ];
        let mut policies = vec![
            json!({"id": "rfid", "rules": ["declare", "rfid-sends", "to-rfid"], "subjects": ["rfid"]}),
            json!({"id": "fusion", "rules": ["declare", "fusion-sends", "to-fusion"], "subjects": ["fusion"]}),
            json!({"id": "router", "rules": ["declare", "forward"], "subjects": ["router"]}),
        ];
        for n in 0..self.cameras {
            let id = format!("camera-{n}");
            rules.push(rule(
                &format!("{id}-sends"),
                json!(["put"]),
                json!(["ingress"]),
                json!([k.sensor(NodeId::Camera(n))]),
            ));
            subjects.push(json!({"id": id, "cert_common_names": [cn(&Role::Camera(n))]}));
            policies
                .push(json!({"id": id, "rules": ["declare", format!("{id}-sends"), "to-cameras"], "subjects": [id]}));
        }
        if !self.viewers.is_empty() {
            rules.push(rule("to-viewers", json!(["put"]), json!(["egress"]), json!([k.tracks(), heartbeat])));
            let names: Vec<String> = self.viewers.iter().map(|v| cn(&Role::Viewer(v.clone()))).collect();
            subjects.push(json!({"id": "viewers", "cert_common_names": names}));
            policies.push(json!({"id": "viewers", "rules": ["declare", "to-viewers"], "subjects": ["viewers"]}));
        }
        json!({
            "enabled": true,
            "default_permission": "deny",
            "rules": rules,
            "subjects": subjects,
            "policies": policies,
        })
    }
}

fn rule(id: &str, messages: Value, flows: Value, key_exprs: Value) -> Value {
    json!({"id": id, "messages": messages, "flows": flows, "permission": "allow", "key_exprs": key_exprs})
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
    std::fs::create_dir_all(dir)?;
    let ca = DevCa::new(&format!("imss {} development CA", policy.keys.room))?;
    let mut written = Vec::new();
    let mut write = |name: String, text: String| -> Result<()> {
        let path = dir.join(name);
        std::fs::write(&path, text)?;
        written.push(path);
        Ok(())
    };
    write("ca.pem".into(), ca.certificate_pem())?;
    write("ca.key".into(), ca.issuer.key().serialize_pem())?;
    for role in policy.roles() {
        let stem = role.common_name(&policy.keys);
        let (cert, key) = ca.issue(&stem, hosts)?;
        write(format!("{stem}.pem"), cert)?;
        write(format!("{stem}.key"), key)?;
    }
    Ok(written)
}
