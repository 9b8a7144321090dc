//! The fusion node's own cost, without a transport: the encoded messages of 20 s of the
//! care-home room (three pairs and the RFID node, in frame order) decoded, validated, ordered
//! and fused. Detections per second = the room's detections over the measured time. The
//! loopback figures (latency, ten rooms) come from `imss node load`. Then a restart's
//! two ways back (replay, snapshot), and the checkpoint's cost per batch, flushed or synced.

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use imss_net::{Checkpoint, Durability, Envelope, FusionConfig, FusionCore, NodeId, VERSION, encode, sensor_body};
use imss_system::Dithering;
use imss_system::{Scenario, System};

fn fusion(c: &mut Criterion) {
    let mut s = Scenario::care_home();
    s.duration = 20.0;
    let system = System::new(s).expect("plans");
    let streams = system.simulate(Dithering::Off).expect("simulates");
    let mut messages = Vec::new();
    let mut detections = 0u64;
    for (k, f) in streams.frames.iter().enumerate() {
        let nodes = (0..f.vision.len() as u32).map(NodeId::Camera).chain([NodeId::Rfid]);
        for (node, body) in nodes.filter_map(|n| sensor_body(f, n, None).map(|b| (n, b))) {
            messages.push(encode(&Envelope {
                v: VERSION,
                room: "bench".into(),
                node,
                seq: k as u64,
                frame: k as u64,
                time: f.time,
                sent: 0.0,
                body,
            }));
        }
        detections += f.vision.iter().flatten().chain(&f.rfid).map(|ms| ms.len() as u64).sum::<u64>();
    }
    let mut g = c.benchmark_group("fusion node, 20 s of the care-home room");
    g.sample_size(10);
    g.throughput(Throughput::Elements(detections));
    g.bench_function("decode, order, fuse", |b| {
        b.iter(|| {
            let mut core = FusionCore::new(&system, "bench", FusionConfig::default(), 0.0).expect("starts");
            let mut out = 0;
            for m in &messages {
                core.receive(m, 0.0).expect("valid");
                out += core.poll(0.0, false).expect("fuses").len();
            }
            out + core.poll(0.0, true).expect("fuses").len()
        })
    });
    // A restart: replaying the 500 frames' inputs, against restoring a snapshot.
    let mut core = FusionCore::new(&system, "bench", FusionConfig::default(), 0.0).expect("starts");
    for m in &messages {
        core.receive(m, 0.0).expect("valid");
        core.poll(0.0, false).expect("fuses");
    }
    core.poll(0.0, true).expect("fuses");
    let log = core.checkpoint().to_vec();
    let snapshot = core.snapshot();
    let bytes = serde_json::to_vec(&snapshot).expect("serialises").len();
    g.throughput(Throughput::Elements(log.len() as u64));
    g.bench_function("restart: replay every frame", |b| {
        b.iter(|| {
            FusionCore::resume(&system, "bench", FusionConfig::default(), 0.0, None, log.clone()).expect("resumes")
        })
    });
    g.throughput(Throughput::Bytes(bytes as u64));
    g.bench_function("restart: restore a snapshot (JSON)", |b| {
        b.iter(|| {
            let s = serde_json::from_slice(&serde_json::to_vec(&snapshot).expect("serialises")).expect("parses");
            FusionCore::resume(&system, "bench", FusionConfig::default(), 0.0, Some(s), Vec::new()).expect("resumes")
        })
    });
    // The checkpoint's cost per batch of one frame (a node at the room's own pace fuses one
    // frame a batch): open, append, wait for the writer; flushed only, or synced to the disk.
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"));
    g.throughput(Throughput::Elements(1));
    for (name, durability) in [("flushed", Durability::Process), ("synced", Durability::Disk)] {
        let path = dir.join(format!("bench-checkpoint-{name}.jsonl"));
        let _ = std::fs::remove_file(&path);
        let mut k = 0;
        g.bench_function(format!("checkpoint: a batch of one frame, {name}"), |b| {
            b.iter_batched(
                || {
                    let _ = std::fs::remove_file(&path);
                },
                |()| {
                    let (mut file, _) = Checkpoint::open_with(&path, durability).expect("opens");
                    file.append(&log[k % log.len()..][..1]).expect("queued");
                    k += 1;
                    file.finish().expect("written")
                },
                BatchSize::PerIteration,
            )
        });
        let _ = std::fs::remove_file(&path);
    }
    g.finish();
}

criterion_group!(benches, fusion);
criterion_main!(benches);
