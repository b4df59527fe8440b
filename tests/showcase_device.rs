//! The showcase scenes (scenes/<name>/, README "Scenes") each render a finite, lit image.

mod common;

use common::*;

/// Each scene renders at 32x32 for 2 iterations with a finite image that is not
/// black, and no validation messages (the lamp behind glass with photons carrying all light, as
/// the plan chooses).
#[test]
fn showcase_scenes_render_finite_lit_images() {
    let Some(ctx) = device() else { return };
    for name in SHOWCASE {
        let scene = load(name);
        let out = render(&ctx, &scene, settings(32, 32, 4000), 2);
        assert_finite(&out.image);
        let mean = out.image.mean_all();
        assert!(mean > 1e-3, "{name}: image mean {mean}");
        let lit = out
            .image
            .pixels
            .iter()
            .filter(|p| p.iter().sum::<f32>() > 1e-3)
            .count();
        assert!(lit >= 32 * 32 / 4, "{name}: only {lit} lit pixels");
    }
    assert_no_validation_messages(&ctx);
}
