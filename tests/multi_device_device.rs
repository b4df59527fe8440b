//! One render on several devices (src/render/device_split.rs), device tier: logical devices on
//! the one test device split each iteration's photon paths by index ranges and add their pass
//! sums exactly, so the image, its layers and the totals are the bits of one device, whatever
//! the split: SPPM with the error estimate, PPM's fixed hit points, a moving scene, and a closed
//! scene whose photon buffers overflow and grow.

mod common;

use std::path::Path;
use std::process::Command;

use common::cli::{scene_arg, stderr};
use common::{exr_bits, TempDir};
use sppm::gpu::{GpuContext, Validation};
use sppm::render::{Mode, RenderOutput, RenderSettings, RenderStats, Renderer};
use sppm::scene::Scene;

/// `n` logical devices on the default device (the first from `common::device`, which fails
/// under CI=true when there is none).
fn devices(n: usize) -> Option<Vec<GpuContext>> {
    let first = common::device()?;
    let mut all = vec![first];
    for _ in 1..n {
        all.push(GpuContext::new(None, Validation::IfInstalled).expect("a second logical device"));
    }
    Some(all)
}

/// The bits of the image, the radii, the photon counts and the error layers.
fn output_bits(out: &RenderOutput) -> Vec<u32> {
    let mut bits = common::image_bits(&out.image);
    bits.extend(out.radius.iter().map(|r| r.to_bits()));
    bits.extend(
        out.photon_count
            .iter()
            .flat_map(|c| [*c as u32, (*c >> 32) as u32]),
    );
    if let Some(e) = &out.error {
        for layer in [&e.bias, &e.noise, &e.bound] {
            bits.extend(layer.iter().map(|v| v.to_bits()));
        }
        bits.extend(e.counted.iter().map(|c| *c as u32));
    }
    bits
}

/// The totals that must not depend on the split.
fn totals(st: &RenderStats) -> [u64; 6] {
    [
        st.iterations as u64,
        st.photons_emitted,
        st.camera_rays,
        st.photon_rays,
        st.grid_entries,
        st.photon_paths_cut,
    ]
}

struct Rendered {
    bits: Vec<u32>,
    totals: [u64; 6],
    photon_capacity: u32,
}

fn render(
    contexts: &[GpuContext],
    scene: &Scene,
    settings: &RenderSettings,
    shares: Option<&[f64]>,
    iterations: u32,
) -> Rendered {
    let mut renderer =
        Renderer::on_devices(contexts, scene, settings.clone()).expect("renderer builds");
    if let Some(shares) = shares {
        renderer.fix_device_shares(shares);
    }
    renderer
        .render(Some(iterations), None, |_| Ok(false))
        .expect("render runs");
    let out = renderer.resolve().expect("resolves");
    let photon_capacity = renderer
        .checkpoint()
        .expect("checkpoint")
        .header
        .totals
        .photon_capacity;
    Rendered {
        bits: output_bits(&out),
        totals: totals(&renderer.stats),
        photon_capacity,
    }
}

/// Each case on one device, then split across two and three logical devices in even, uneven
/// and empty shares: the same bits and totals every time. A render one iteration short differs
/// (the comparison sees a difference where there is one).
#[test]
fn split_renders_give_the_bits_of_one_device_whatever_the_split() {
    let Some(contexts) = devices(3) else {
        return;
    };
    let one = &contexts[..1];
    let cases: [(&str, RenderSettings); 4] = [
        (
            "cornell-spheres",
            RenderSettings {
                error_estimate: true,
                ..common::settings(24, 20, 576)
            },
        ),
        (
            "cornell",
            RenderSettings {
                mode: Mode::Ppm,
                hit_points_per_pixel: 2,
                ..common::settings(20, 20, 640)
            },
        ),
        ("motion-blur", common::settings(20, 16, 512)),
        (
            "furnace",
            RenderSettings {
                max_depth: 12,
                ..common::settings(16, 16, 1024)
            },
        ),
    ];
    for (name, settings) in cases {
        let mut scene = common::load(name);
        if name == "furnace" {
            // White walls: every path stores a photon at each of its 12 bounces, three times
            // the 4 per path the photon buffers start with.
            for m in &mut scene.materials {
                m.base_color = glam::Vec3::ONE;
            }
        }
        let alone = render(one, &scene, &settings, None, 6);
        let initial = render(one, &scene, &settings, None, 0).photon_capacity;
        let short = render(one, &scene, &settings, None, 5);
        assert!(alone.bits != short.bits, "{name}: 5 iterations are not 6");
        let splits: [(&[GpuContext], Option<&[f64]>); 6] = [
            (&contexts[..2], None),
            (&contexts[..2], Some(&[0.25, 0.75])),
            (&contexts[..2], Some(&[0.0, 1.0])),
            (&contexts[..2], Some(&[1.0, 0.0])),
            (&contexts[..3], Some(&[0.6, 0.1, 0.3])),
            (&contexts[..3], None),
        ];
        for (devices, shares) in splits {
            let split = render(devices, &scene, &settings, shares, 6);
            let what = format!("{name} on {} devices, shares {shares:?}", devices.len());
            assert!(split.bits == alone.bits, "{what}: other bits");
            assert_eq!(split.totals, alone.totals, "{what}: other totals");
            if name == "furnace" && shares == Some(&[1.0, 0.0]) {
                // The first device, with every path, overflows its initial photon buffers, and
                // the iteration is run again on both.
                assert!(
                    split.photon_capacity > initial,
                    "{what}: the photon buffers never grew from {initial}"
                );
            }
        }
    }
}

fn sppm_render(scene: &str, out: &Path, device: &str) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sppm"))
        .args(["render", scene, "-o", out.to_str().expect("utf-8 path")])
        .args(["--width", "24", "--height", "24", "--photons", "576"])
        .args(["--iterations", "5", "--seed", "3", "--error"])
        .args(["--device", device])
        .output()
        .expect("sppm runs")
}

/// `sppm render --device 0,0` writes the bits `--device 0` does and reports each device's share
/// and the exchange; a malformed list is refused by name.
#[test]
fn device_lists_on_the_command_line() {
    if common::device().is_none() {
        return;
    }
    let dir = TempDir::new("device-list");
    let scene = scene_arg("cornell-spheres");
    let (one, two) = (dir.path("one.exr"), dir.path("two.exr"));
    let out = sppm_render(&scene, &one, "0");
    assert!(out.status.success(), "{}", stderr(&out));
    let out = sppm_render(&scene, &two, "0,0");
    assert!(out.status.success(), "{}", stderr(&out));
    let said = stderr(&out);
    assert!(said.contains("devices (last iteration)"), "{said}");
    assert!(said.contains("exchange per iteration"), "{said}");
    assert!(exr_bits(&one) == exr_bits(&two), "--device 0,0: other bits");
    for (list, named) in [
        ("0,,0", "an entry of the list is empty"),
        ("0,no-such", "no-such"),
    ] {
        let out = sppm_render(&scene, &dir.path("bad.exr"), list);
        assert!(!out.status.success(), "--device {list} was taken");
        assert!(stderr(&out).contains(named), "{}", stderr(&out));
        assert!(
            !dir.path("bad.exr").exists(),
            "--device {list} wrote an image"
        );
    }
}
