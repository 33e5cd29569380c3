//! Scratch preview (temporary).
use irispath_synth::*;
use std::io::Write;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let w: u32 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(512);
    let night = args.get(2).map(|s| s == "night").unwrap_or(false);
    let t: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(2.0);
    let cfg = SynthConfig::new(20.0, night, (w, w * 3 / 4));
    let t0 = std::time::Instant::now();
    let sc = Scenario::new(&cfg).unwrap();
    eprintln!("new {:?}", t0.elapsed());
    let sched = sc.schedule();
    let stamp = sc.start_unix_ns() + (t * 1e9) as u64;
    let rgb = sched
        .iter()
        .find(|s| s.sensor == SensorId::Rgb && s.stamp_ns >= stamp)
        .unwrap();
    let ir = sched
        .iter()
        .find(|s| s.sensor == SensorId::Ir && s.stamp_ns >= stamp)
        .unwrap();
    if let Ok(n) = std::env::var("REPEAT") {
        let n: usize = n.parse().unwrap();
        let _ = sc.render(rgb);
        let t0 = std::time::Instant::now();
        for _ in 0..n {
            let _ = sc.render(rgb);
        }
        eprintln!("rgb x{n}: {:?} per frame", t0.elapsed() / n as u32);
        return;
    }
    for (s, name) in [(rgb, "rgb"), (ir, "ir")] {
        let t0 = std::time::Instant::now();
        let d = sc.render(s);
        eprintln!("{name} {:?}", t0.elapsed());
        let t0 = std::time::Instant::now();
        let _ = sc.render(s);
        eprintln!("{name} again {:?}", t0.elapsed());
        if let SensorData::Image(img) = d {
            let path = format!(
                "/tmp/prev_{name}.p{}m",
                if name == "rgb" { "p" } else { "g" }
            );
            let mut f = std::fs::File::create(&path).unwrap();
            if name == "rgb" {
                write!(f, "P6\n{} {}\n255\n", img.width, img.height).unwrap();
                f.write_all(&img.data).unwrap();
            } else {
                let vals: Vec<u16> = img
                    .data
                    .chunks(2)
                    .map(|c| u16::from_le_bytes([c[0], c[1]]))
                    .collect();
                let lo = *vals.iter().min().unwrap() as f64;
                let hi = *vals.iter().max().unwrap() as f64;
                eprintln!("ir range {lo} {hi}");
                write!(f, "P5\n{} {}\n255\n", img.width, img.height).unwrap();
                let b: Vec<u8> = vals
                    .iter()
                    .map(|&v| ((v as f64 - lo) / (hi - lo) * 255.0) as u8)
                    .collect();
                f.write_all(&b).unwrap();
            }
        }
    }
    let ci = sc.class_image(SensorId::Rgb, rgb.stamp_ns).unwrap();
    let mut f = std::fs::File::create("/tmp/prev_class.pgm").unwrap();
    write!(f, "P5\n{} {}\n255\n", ci.width, ci.height).unwrap();
    let b: Vec<u8> = ci
        .classes
        .iter()
        .map(|&c| if c == 255 { 255 } else { c * 50 })
        .collect();
    f.write_all(&b).unwrap();
    for sensor in [SensorId::Velodyne, SensorId::Mid360, SensorId::Hap] {
        let s = sched
            .iter()
            .find(|s| s.sensor == sensor && s.stamp_ns >= stamp)
            .unwrap();
        let t0 = std::time::Instant::now();
        let d = sc.render(s);
        let n = match &d {
            SensorData::Cloud(c) => c.width as usize,
            SensorData::Livox(l) => l.points.len(),
            _ => 0,
        };
        eprintln!("{sensor:?} {n} points {:?}", t0.elapsed());
    }
    let t0 = std::time::Instant::now();
    let truth = sc.truth();
    let js = serde_json::to_string(&truth).unwrap();
    eprintln!("truth {} bytes {:?}", js.len(), t0.elapsed());
    std::fs::write("/tmp/prev_truth.json", js).unwrap();
}
