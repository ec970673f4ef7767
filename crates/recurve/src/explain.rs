//! [`Reconstruction::explain`]: the estimates and the parameters chosen from them, in words
//! (`recurve reconstruct --explain`, and `Result.explain()` in Python). Every figure printed is
//! also in the output's `params` (`params.estimates`, `params.depth_rule`, …).

use crate::params::{FeatureParams, PruneParams};
use crate::pipeline::Reconstruction;
use std::fmt::Write;

impl Reconstruction {
    /// The estimates and the chosen parameters, in words; lengths in input units.
    pub fn explain(&self) -> String {
        let p = &self.params;
        let e = &p.estimates;
        let u = p.unit;
        let len = |x: f64| format!("{:.4}", x * u);
        let mut s = String::new();
        // Writing to a String cannot fail.
        let mut line = |text: String| {
            let _ = writeln!(s, "{text}");
        };
        line(format!(
            "estimates from {} points (lengths in input units; cell = {}):",
            e.points,
            len(1.0 / p.depth as f64)
        ));
        let kept = e.sampled as f64 * (1.0 - e.isolated_fraction);
        line(format!(
            "  sampling spacing  {}  median distance to the nearest neighbour over {kept:.0} \
             sampled points that are not isolated",
            len(e.spacing)
        ));
        line(format!(
            "  widest gap        {}  {:.0} % of those points have their 2nd neighbour closer",
            len(e.gap),
            100.0 * crate::stages::estimate::GAP_QUANTILE
        ));
        line(format!(
            "  background        {:.1} outliers expected in the box ({:.1} % of the input); \
             {:.1} % of the sampled points are isolated",
            e.expected_outliers,
            100.0 * e.expected_outliers / e.points.max(1) as f64,
            100.0 * e.isolated_fraction
        ));
        match e.noise_width {
            Some(w) => line(format!(
                "  noise width       {}  RMS distance of the points from the initial curves \
                 ({:.2} cells)",
                len(w),
                w * p.depth as f64
            )),
            None => line("  noise width       unknown (no curve had 3 points around it)".into()),
        }
        line(format!(
            "  bend              {:.3}  median distance of a sample from its neighbours' chord, per \
             chord length (about 0.6·noise/spacing)",
            e.bend
        ));
        line("parameters:".into());
        let depth_why = match (&self.depth_choice, p.depth_rule) {
            (Some(c), Some(rule)) => {
                let (lo, hi) = c.scan.iter().fold((usize::MAX, 0), |(a, b), x| {
                    (a.min(x.depth), b.max(x.depth))
                });
                format!(
                    "from d0 = {} (1 / median 6th-neighbour distance {}), {} scales tried \
                     ({lo}..{hi}): {}",
                    c.d0,
                    len(c.knn6_median),
                    c.scan.len(),
                    rule.describe()
                )
            }
            _ => "as given".into(),
        };
        line(format!(
            "  d = {} cells per side (cell {} = {:.1} spacings), {depth_why}",
            p.depth,
            len(1.0 / p.depth as f64),
            if e.spacing > 0.0 {
                1.0 / (p.depth as f64 * e.spacing)
            } else {
                f64::NAN
            }
        ));
        if let Some(f) = &self.stats.finer_solid {
            let shape = |(n, closed): (usize, usize)| format!("{n} curves ({closed} closed)");
            let z = f.z.map_or(String::new(), |z| {
                format!(", Vuong z = {z:.1} against the first pass")
            });
            let outcome = match f.curves {
                None => format!("that run failed: d = {} kept", f.first_depth),
                Some(c) if f.kept && c == f.first_curves => format!(
                    "{}, as at d = {}{z}: d = {} kept",
                    shape(c),
                    f.first_depth,
                    f.depth
                ),
                Some(c) if f.kept => format!(
                    "{} against {} at d = {}, explaining the points better by Stage 14's \
                     margins{z}: d = {} kept",
                    shape(c),
                    shape(f.first_curves),
                    f.first_depth,
                    f.depth
                ),
                Some(c) if c != f.first_curves => format!(
                    "{} against {} at d = {}, not explaining the points better by Stage 14's \
                     margins{z}: d = {} kept",
                    shape(c),
                    shape(f.first_curves),
                    f.first_depth,
                    f.first_depth
                ),
                Some(_) => format!(
                    "the same curves, but they explain the points significantly worse{z}: d = {} \
                     kept",
                    f.first_depth
                ),
            };
            line(format!(
                "  finer candidate (Stage 14a): at d = {} the band's filled pin-holes are over \
                 {:.0} % of its cells but within sampling error (Poisson, {:.0} %); run there: \
                 {outcome}",
                f.depth,
                100.0 * crate::stages::density::MAX_HOLE_FRACTION,
                100.0 * crate::stages::density::HOLE_TEST_LEVEL
            ));
        }
        if let Some(r) = self.stats.resolution.as_ref().filter(|r| r.fired()) {
            let tried: Vec<String> = r
                .candidates
                .iter()
                .map(|c| match c.loglik {
                    Some(l) => format!(
                        "{} ({:+.3} nats per point)",
                        c.depth,
                        (l - r.first_loglik) / r.scored.max(1) as f64
                    ),
                    None => format!("{} (no curves)", c.depth),
                })
                .collect();
            let outcome = if r.chosen == r.first_depth {
                format!(
                    "none explains them better by {} nats per point: d = {} kept",
                    crate::stages::resolution::MIN_GAIN_PER_POINT,
                    r.first_depth
                )
            } else {
                format!("d = {} kept", r.chosen)
            };
            line(format!(
                "  finer grids (Stage 14): the curves at the scan's d = {} leave {:.1} % of {} \
                 scored points unexplained where no outliers are expected; tried d = {}; {outcome}",
                r.first_depth,
                100.0 * r.first_background,
                r.scored,
                tried.join(", ")
            ));
        }
        if let Some(j) = &self.stats.junction {
            let tried: Vec<String> = j
                .candidates
                .iter()
                .map(|c| match (c.ends, c.coverage) {
                    (Some(e), Some(cov)) => format!(
                        "{} (junctions {}, free ends {}, {:.0} % of the first curves covered)",
                        c.depth,
                        e.attached,
                        e.free,
                        100.0 * cov
                    ),
                    _ => format!("{} (failed)", c.depth),
                })
                .collect();
            let outcome = if j.chosen == j.first_depth {
                format!("none parts them: d = {} kept", j.first_depth)
            } else {
                format!("d = {} kept", j.chosen)
            };
            line(format!(
                "  junctions (Stage 14b): among outliers, at d = {} ends of open curves lie on \
                 other curves (junctions {}, free ends {}), the mark of bands merged by a coarse \
                 grid or of a real T; tried d = {}; {outcome}",
                j.first_depth,
                j.first.attached,
                j.first.free,
                tried.join(", ")
            ));
        }
        let base_tau = p.all.tau_for(p.depth);
        let tau_why = if p.all.segment.min_cells.is_some() {
            "as given".to_string()
        } else {
            let rule = format!(
                "max({}, round({}·d))",
                crate::params::SegmentParams::MIN_TAU,
                crate::params::SegmentParams::DEFAULT_TAU_RATIO
            );
            if p.tau > base_tau {
                format!(
                    "raised from {rule} = {base_tau} to the segment size that background alone \
                     is unlikely to reach anywhere in the grid"
                )
            } else {
                rule
            }
        };
        line(format!(
            "  τ = {} cells: smaller segments are outliers ({tau_why}); {} segments kept, {} \
             removed",
            p.tau, self.stats.segments_kept, self.stats.segments_removed
        ));
        let gaps = match self.stats.filled_gap_cells {
            0 => String::new(),
            g => format!(
                ", and {g} cells of larger voids that the sampling density around them explains"
            ),
        };
        line(format!(
            "  min points per cell = {}: a cell with fewer is empty (background rate {:.3} \
             points per cell); enclosed holes under {} cells filled{gaps}",
            p.min_points, p.background_rate, p.fill_holes_below
        ));
        let default = |given: bool| if given { "default" } else { "as given" };
        line(format!(
            "  ξ = {} cells ({}): shorter skeleton branches are pruned ({}; in cells, so it \
             follows d)",
            p.xi,
            len(p.xi / p.depth as f64),
            default(p.xi == PruneParams::DEFAULT_BRANCH_LENGTH)
        ));
        line(format!(
            "  n = {} bilateral normal-filter passes ({})",
            p.iterations,
            default(p.iterations == FeatureParams::DEFAULT_NORMAL_ITERATIONS)
        ));
        let clean = crate::stages::interpolate::CLEAN_RATIO;
        line(if self.interpolation.applied {
            format!(
                "  clean samples (bend {:.3} < {clean}): the curves run through {} samples",
                e.bend, self.interpolation.points_used
            )
        } else if let Some(share) = self.interpolation.background_share {
            format!(
                "  clean samples (bend {:.3} < {clean}) among outliers: {:.0} % of the points \
                 near the curves are expected to be background (over {:.0} %), so the curves \
                 are fitted, not run through the samples",
                e.bend,
                100.0 * share,
                100.0 * crate::stages::interpolate::MAX_BACKGROUND_SHARE
            )
        } else {
            format!(
                "  noisy samples (bend {:.3} ≥ {clean}, or switched off): the curves are fitted",
                e.bend
            )
        });
        if self.interpolation.crust {
            line(format!(
                "  samples sparse for the grid (at least {} cells apart, or its curves within a \
                 cell of under {:.0} % of them), and they form curves: each sample is joined \
                 to its neighbours (NN-crust)",
                crate::stages::projection::SPARSE_SPACING_CELLS,
                100.0 * crate::stages::interpolate::CRUST_MIN_COVERED
            ));
        }
        if let Some(r) = &self.stats.ridge {
            line(format!(
                "  ridge split: the noise spans {:.1} cells, so a second pass emptied {} cells \
                 ({} points) holding under {} of the largest count within {} cells, to \
                 separate curves whose noise bands overlap",
                r.noise_cells, r.cells, r.points, p.all.ridge.threshold, r.radius
            ));
        }
        if let Some(c) = &self.stats.ridge_check {
            let unsplit = c
                .unsplit_loglik
                .map_or("no curves".to_string(), |l| format!("{l:.0} nats"));
            let z = c.z.map_or(String::new(), |z| format!(", Vuong z = {z:.1}"));
            line(if c.kept_split {
                format!(
                    "  ridge split checked: at d = {} the split run explains the {} scored points \
                     better than a run without it ({:.0} against {unsplit}{z}), so it stands",
                    c.depth, c.scored, c.split_loglik
                )
            } else {
                format!(
                    "  ridge split dropped: the noise spans {:.1} cells, but at d = {} a run without \
                     the split explains the {} scored points better ({unsplit} against {:.0}{z}), \
                     so its curves are kept (the split would have emptied {} cells, {} points)",
                    c.split.noise_cells, c.depth, c.scored, c.split_loglik, c.split.cells, c.split.points
                )
            });
        }
        if self.stats.corners_restored > 0 {
            let rays = match self.stats.ray_apexes {
                0 => String::new(),
                k => format!(
                    "; {k} of them acute, their apexes moved to where two rays fitted to the points meet"
                ),
            };
            line(format!(
                "  corners: {} restored, {} of them between straight pieces of the points (corners \
                 closer together than the arms' window){rays}",
                self.stats.corners_restored, self.stats.piece_corners
            ));
        }
        let g = &self.stats.gaps;
        if g.joined > 0 {
            line(format!(
                "  long gaps: {} joined ({} round a corner, {} fragments along them replaced), \
                 of {} tested: the points along each are the background's with probability \
                 under {} / pairs, over {}x its count, and evenly along at least {:.0} % of it",
                g.joined,
                g.corners,
                g.fragments,
                g.tested,
                p.all.gaps.max_p,
                p.all.gaps.min_excess,
                100.0 * p.all.gaps.min_coverage
            ));
        }
        if self.stats.polygons > 0 {
            line(format!(
                "  polygons: {} curves refitted as polygons (straight sides between corners the \
                 points show, fitting them as well as the curves did)",
                self.stats.polygons
            ));
        }
        if let Some(r) = self.stats.polish.as_ref().filter(|r| r.curves > 0) {
            line(format!(
                "  polish: {} curves, {} vertices moved to local quadratic fits of the points (the \
                 ones between onto their chords); median window {:.1} noise widths, the widest \
                 whose fit stays within {} standard errors of the narrower ones' ({} points \
                 used)",
                r.curves, r.moves, r.median_scale, p.all.polish.gamma, r.points_used
            ));
        }
        if self.stats.self_crossings_undone > 0 {
            line(format!(
                "  self-crossings: {} undone (within {} cells of arc; the vertices between the \
                 crossing edges visited the other way round)",
                self.stats.self_crossings_undone, p.all.untangle.max_loop_cells
            ));
        }
        if let Some(r) = &self.stats.ring {
            line(ring_line(r));
        }
        for t in &self.stats.doubled.tests {
            if !t.doubled() {
                continue;
            }
            line(format!(
                "  doubled band: curve {} has two bands of points ({} points, means {:.1} widths \
                 apart, density between them {:.2} of that on them, fit gain {:.0} over a \
                 penalty of {:.0}): {}",
                t.curve,
                t.points,
                t.separation,
                t.dip,
                t.gain,
                t.penalty,
                if t.split {
                    format!(
                        "split into two curves by rerunning the pipeline on each band's points \
                         (the reruns discarded {} points as outliers)",
                        t.rerun_outliers
                    )
                } else {
                    format!("left whole ({})", t.note)
                }
            ));
        }
        let stray = &self.stats.stray;
        if stray.dropped > 0 {
            let points: usize = stray
                .tests
                .iter()
                .filter(|t| t.dropped)
                .map(|t| t.points)
                .sum();
            line(format!(
                "  stray curves: {} dropped ({points} points in their bands, no more than the \
                 background the curves leave unexplained puts there: {} points, {:.3} per unit \
                 area){}",
                stray.dropped,
                stray.unexplained,
                stray.density,
                if stray.spikes > 0 {
                    format!(
                        "; {} vertices removed where a dropped curve met a kept one that \
                         turns back there",
                        stray.spikes
                    )
                } else {
                    String::new()
                }
            ));
        }
        let closed = self.curves.iter().filter(|c| c.closed).count();
        line(if self.interpolation.crust {
            format!(
                "result: {} curves ({closed} closed) through all {} points (the grid stages had \
                 discarded {})",
                self.curves.len(),
                self.stats.input_points,
                self.stats.outlier_points
            )
        } else if let Some(bg) = self.stats.ring.as_ref().and_then(|r| r.background_points) {
            format!(
                "result: {} curve ({closed} closed), the model's; about {bg} points ({:.1} %) \
                 background to it (the grid stages had discarded {})",
                self.curves.len(),
                100.0 * bg as f64 / self.stats.input_points.max(1) as f64,
                self.stats.outlier_points
            )
        } else {
            format!(
                "result: {} curves ({closed} closed); {} points ({:.1} %) discarded as outliers",
                self.curves.len(),
                self.stats.outlier_points,
                100.0 * self.stats.outlier_points as f64 / self.stats.input_points.max(1) as f64
            )
        });
        s
    }
}

/// Stage 13's line of [`Reconstruction::explain`].
fn ring_line(r: &crate::stages::ring::RingFit) -> String {
    use crate::stages::ring::{MAX_EXTRA_BACKGROUND, MIN_OPENING, PRETEST_WIDTH};
    let (Some(ll), Some(bg)) = (r.ring_loglik, r.ring_background) else {
        return format!(
            "  ring model: one closed curve fitted to {} points, stopped after its coarse round \
             ({} EM iterations): width {:.4}, over {PRETEST_WIDTH} times the curves' {:.4}; the \
             curves kept",
            r.points, r.iterations, r.ring_sigma, r.curves_sigma
        );
    };
    use crate::stages::ring::ModelChoice;
    let verdict = match r.choice {
        ModelChoice::Ring => "the ring replaced the curves".to_string(),
        ModelChoice::Chain => format!(
            "an open chain fitted the same way is the better model (log-likelihood {:.0}, \
             {:.0} degrees of freedom against the ring's {:.0}) and replaced the curves",
            r.chain_loglik.unwrap_or(f64::NAN),
            r.chain_dof.unwrap_or(f64::NAN),
            r.ring_dof
        ),
        ModelChoice::Curves if r.chain_beats_ring() => format!(
            "an open chain fitted the same way is the better model (log-likelihood {:.0}), but \
             it does not beat the curves; the curves kept",
            r.chain_loglik.unwrap_or(f64::NAN)
        ),
        ModelChoice::Curves if ll <= r.curves_loglik => {
            "the curves explain the points better; kept".to_string()
        }
        // `decide` charges the ring its degrees of freedom (AIC): a ring a few nats ahead of
        // the curves loses there, and this line used to fall through to the opening's verdict
        // (a 5 %-noise ellipse: "opens only 8.7 widths (under 2 …)").
        ModelChoice::Curves if ll - r.ring_dof <= r.curves_loglik => format!(
            "the ring is ahead by {:.0} nats, no more than its {:.0} degrees of freedom (AIC); \
             the curves kept",
            ll - r.curves_loglik,
            r.ring_dof
        ),
        ModelChoice::Curves if r.ring_sigma > r.curves_sigma => {
            "the ring fits only by widening its band; the curves kept".to_string()
        }
        ModelChoice::Curves if bg > r.curves_background + MAX_EXTRA_BACKGROUND => {
            "the ring fits only by calling more points background; the curves kept".to_string()
        }
        ModelChoice::Curves if r.opening < MIN_OPENING => format!(
            "the ring opens only {:.1} widths (under {MIN_OPENING}: an open curve traced there \
             and back); the curves kept",
            r.opening
        ),
        ModelChoice::Curves => "the ring does not beat the curves; kept".to_string(),
    };
    format!(
        "  ring model: one closed curve of {} nodes fitted to {} points ({} EM iterations): \
         log-likelihood {ll:.0} against the curves' {:.0} over {} points, width {:.4} against {:.4}, background \
         {:.1} % against {:.1} %, opening {:.1} widths: {verdict}",
        r.nodes,
        r.points,
        r.iterations,
        r.curves_loglik,
        r.scored,
        r.ring_sigma,
        r.curves_sigma,
        100.0 * bg,
        100.0 * r.curves_background,
        r.opening,
    )
}

#[cfg(test)]
mod tests {
    use crate::synth::{self, Outliers, Shape, SynthParams};
    use crate::{Params, Pipeline};

    #[test]
    fn explain_names_every_estimate_and_parameter() {
        let case = synth::generate(&SynthParams {
            n: 2000,
            noise: 0.005,
            outliers: Outliers::Count(200),
            ..SynthParams::new(Shape::Ellipse)
        })
        .unwrap();
        let rec = Pipeline::new(Params::default()).run(&case.points).unwrap();
        let text = rec.explain();
        for word in [
            "sampling spacing",
            "widest gap",
            "background",
            "noise width",
            "d = ",
            "τ = ",
            "ξ = ",
            "n = ",
            "min points per cell",
        ] {
            assert!(text.contains(word), "{word} missing from:\n{text}");
        }
        assert!(
            text.contains(&format!("d = {} cells", rec.params.depth)),
            "{text}"
        );
        assert!(rec.params.estimates.noise_width.is_some());
        // The chosen rule is named; an explicit d says so.
        assert!(text.contains("scales tried"), "{text}");
        let given = Pipeline::new(Params::default().with_depth(30))
            .run(&case.points)
            .unwrap();
        assert!(given.explain().contains("d = 30 cells"));
        assert!(given.explain().contains("as given"));
    }

    /// Stage 13's verdict names the test that kept the curves: the ring's degrees of freedom
    /// (AIC) where it is ahead by fewer nats than them, its opening only where that failed.
    #[test]
    fn the_ring_verdict_names_the_test_that_failed() {
        use crate::stages::ring::{ModelChoice, RingFit};
        // A 5 %-noise ellipse's numbers (shared case `ellipse_n5_o0`).
        let fit = RingFit {
            points: 3000,
            scored: 1500,
            curves_loglik: 709.0,
            curves_sigma: 0.0599,
            ring_loglik: Some(718.0),
            ring_sigma: 0.0593,
            ring_background: Some(0.0),
            opening: 8.7,
            nodes: 32,
            ring_dof: 24.8,
            ..RingFit::default()
        };
        assert_eq!(fit.decide(), ModelChoice::Curves);
        let line = super::ring_line(&fit);
        assert!(line.contains("degrees of freedom"), "{line}");
        assert!(!line.contains("opens only"), "{line}");
        let narrow = RingFit {
            ring_loglik: Some(800.0),
            opening: 1.5,
            ..fit
        };
        assert_eq!(narrow.decide(), ModelChoice::Curves);
        assert!(super::ring_line(&narrow).contains("opens only 1.5 widths"));
    }
}
