//! Tissue along depth: layers that scale the needle's curvature, a per-trial curvature scale and
//! a smooth random variation, flattened into piecewise-constant depth segments so that the
//! needle still moves on exact arcs between segment boundaries (mm, 1/mm).

use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::scenario::TissueSpec;

/// One depth interval of constant curvature.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Start depth, mm.
    pub start: f64,
    /// Curvature in this segment, 1/mm (≥ 0; the bevel gives the sign).
    pub curvature: f64,
    /// Index of the tissue layer this segment belongs to.
    pub layer: usize,
}

/// Curvature as a function of depth for one trial.
#[derive(Debug, Clone, PartialEq)]
pub struct TissueProfile {
    segments: Vec<Segment>,
}

/// Number of sinusoids that make up the smooth variation along depth.
const VARIATION_MODES: usize = 6;

impl TissueProfile {
    /// Build the profile for a needle of curvature `k0` (1/mm) up to `depth` mm.
    /// `trial_scale` multiplies everything (per-trial curvature uncertainty); the smooth
    /// variation (if `spec.variation_std > 0`) is drawn from `rng`.
    pub fn build<R: Rng>(
        spec: &TissueSpec,
        k0: f64,
        trial_scale: f64,
        depth: f64,
        rng: &mut R,
    ) -> Self {
        let mut segments = Vec::new();
        let variation =
            (spec.variation_std > 0.0).then(|| SmoothField::draw(spec.variation_length, rng));
        for (i, layer) in spec.layers.iter().enumerate() {
            let end = spec.layers.get(i + 1).map_or(f64::INFINITY, |l| l.start);
            let base = k0 * trial_scale * layer.curvature_scale;
            match &variation {
                None => segments.push(Segment {
                    start: layer.start,
                    curvature: base,
                    layer: i,
                }),
                Some(field) => {
                    let mut z = layer.start;
                    let stop = end.min(depth.max(layer.start));
                    loop {
                        let next = ((z / spec.variation_step).floor() + 1.0) * spec.variation_step;
                        let mid = 0.5 * (z + next.min(end));
                        let factor = (1.0 + spec.variation_std * field.at(mid)).max(0.0);
                        segments.push(Segment {
                            start: z,
                            curvature: base * factor,
                            layer: i,
                        });
                        if next >= stop {
                            break;
                        }
                        z = next;
                    }
                }
            }
        }
        Self { segments }
    }

    /// A homogeneous profile of constant curvature `k` (1/mm).
    pub fn uniform(k: f64) -> Self {
        Self {
            segments: vec![Segment {
                start: 0.0,
                curvature: k,
                layer: 0,
            }],
        }
    }

    /// All segments in order of depth.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Index of the segment containing depth `z`.
    pub fn index_at(&self, z: f64) -> usize {
        self.segments
            .partition_point(|s| s.start <= z)
            .saturating_sub(1)
    }

    /// Depth at which segment `i` ends (infinite for the last).
    pub fn end_of(&self, i: usize) -> f64 {
        self.segments.get(i + 1).map_or(f64::INFINITY, |s| s.start)
    }

    /// Curvature at depth `z`, 1/mm.
    pub fn curvature_at(&self, z: f64) -> f64 {
        self.segments[self.index_at(z)].curvature
    }
}

/// A smooth zero-mean, unit-variance random function of depth: a sum of sinusoids with random
/// phases and wavelengths around the correlation length.
#[derive(Debug, Clone, PartialEq)]
struct SmoothField {
    modes: [(f64, f64); VARIATION_MODES],
}

impl SmoothField {
    fn draw<R: Rng>(length: f64, rng: &mut R) -> Self {
        let mut modes = [(0.0, 0.0); VARIATION_MODES];
        for m in &mut modes {
            let g: f64 = StandardNormal.sample(rng);
            let wavenumber = (1.0 + 0.3 * g).abs().max(0.2) / length;
            let phase = rng.random::<f64>() * std::f64::consts::TAU;
            *m = (wavenumber, phase);
        }
        Self { modes }
    }

    fn at(&self, z: f64) -> f64 {
        let amp = (2.0 / VARIATION_MODES as f64).sqrt();
        self.modes
            .iter()
            .map(|(k, p)| amp * (k * z + p).cos())
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::LayerSpec;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn two_layers() -> TissueSpec {
        TissueSpec {
            layers: vec![
                LayerSpec {
                    name: "gel".into(),
                    start: 0.0,
                    curvature_scale: 1.0,
                },
                LayerSpec {
                    name: "pork".into(),
                    start: 40.0,
                    curvature_scale: 1.5,
                },
            ],
            ..TissueSpec::default()
        }
    }

    #[test]
    fn layers_scale_curvature() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let p = TissueProfile::build(&two_layers(), 0.002, 1.0, 120.0, &mut rng);
        assert_eq!(p.curvature_at(10.0), 0.002);
        assert!((p.curvature_at(50.0) - 0.003).abs() < 1e-15);
        assert_eq!(p.end_of(0), 40.0);
    }

    #[test]
    fn variation_is_piecewise_and_keeps_layer_boundaries() {
        let mut spec = two_layers();
        spec.variation_std = 0.2;
        spec.variation_step = 5.0;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let p = TissueProfile::build(&spec, 0.002, 1.0, 120.0, &mut rng);
        assert!(p.segments().iter().any(|s| s.start == 40.0 && s.layer == 1));
        assert!(p.segments().windows(2).all(|w| w[1].start > w[0].start));
        let ks: Vec<f64> = p.segments().iter().map(|s| s.curvature).collect();
        assert!(ks.iter().any(|k| (k - 0.002).abs() > 1e-5));
    }
}
