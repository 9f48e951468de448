//! Many configurations over one log: the path of a parameter sweep.
//!
//! A sweep runs the same log through N configurations that mostly differ in the filter, the CAZ
//! or the cabin drive, not in the arm. The arm's half of every sample (input screening, Calc
//! Gact, the yaw drive, `G_act`, `theta_true`, `G_lead`, `G_sim`: [`Cue::arm_step`]) depends
//! only on the arm's part of a configuration ([`Cue::same_arm`]), so it is computed once per
//! distinct arm into a trace ([`arm_trace`]), and each configuration runs only its cabin's half
//! over that trace ([`cabin_pass`]). A configuration that writes none of Holly's accelerations
//! or head-frame columns skips them too ([`Measures::Cabin`]). The outputs are those of
//! [`Cue::step`] bit for bit (tested against it for every filter).
//!
//! No allocation: the caller provides the trace and receives each output sample in `sink`
//! (typically writing the columns it wants into a structure-of-arrays buffer,
//! `[column][configuration][sample]`).

use crate::columns::Column;
use crate::cue::{ArmSample, Cue, CueInput, CueOutput, CueState};

/// Which measures a pass computes besides the cabin's path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Measures {
    /// Every column of [`CueOutput`].
    All,
    /// All but Holly's accelerations (`alpha_*`) and the head-frame columns (`omega_head_*`,
    /// `f_head_*`), which then read NaN: the measures of `coham summary` need none of them.
    Cabin,
}

impl Measures {
    /// The least that computes every column of `columns`.
    pub fn for_columns<'a>(columns: impl IntoIterator<Item = &'a Column>) -> Self {
        if columns.into_iter().any(|c| needs_head(c.field)) {
            Measures::All
        } else {
            Measures::Cabin
        }
    }
}

/// Does the [`CueOutput`] field `field` need the cabin angle's sine and cosine (Holly's
/// accelerations, the head's motion)?
pub fn needs_head(field: &str) -> bool {
    field.starts_with("alpha_") || field.starts_with("omega_head_") || field.starts_with("f_head_")
}

/// The arm's half of `inputs` for `cue` from state `st` (advanced), into `trace`
/// (`min(inputs.len(), trace.len())` samples).
pub fn arm_trace(cue: &Cue, st: &mut CueState, inputs: &[CueInput], trace: &mut [ArmSample]) {
    for (a, i) in trace.iter_mut().zip(inputs) {
        *a = cue.arm_step(st, *i);
    }
}

/// The cabin's half of each sample of `trace` for `cue` from state `st`, handing each output
/// (with its index) to `sink`. `trace` must come from [`arm_trace`] of a configuration with
/// [`Cue::same_arm`] and the same starting arm state ([`run`] sees to both). The arm's part of
/// `st` is not advanced.
pub fn cabin_pass(
    cue: &Cue,
    st: &mut CueState,
    trace: &[ArmSample],
    measures: Measures,
    mut sink: impl FnMut(usize, &CueOutput),
) {
    match measures {
        Measures::All => {
            for (k, a) in trace.iter().enumerate() {
                sink(k, &cue.cabin_step::<true>(st, a));
            }
        }
        Measures::Cabin => {
            for (k, a) in trace.iter().enumerate() {
                sink(k, &cue.cabin_step::<false>(st, a));
            }
        }
    }
}

/// A placeholder sample (the arm at rest at the safe input), to fill a trace buffer before
/// [`arm_trace`] writes it.
pub fn rest_sample(cue: &Cue) -> ArmSample {
    cue.arm_step(&mut CueState::baseline(cue), CueInput::SAFE)
}

/// Each configuration's arm group: `groups[i]` is the index of the first configuration whose
/// arm equals that of `cues[i]` ([`Cue::same_arm`]); returns how many distinct arms there are.
/// Configurations with the same group share one [`arm_trace`].
pub fn arm_groups(cues: &[Cue], groups: &mut [usize]) -> usize {
    let mut distinct = 0;
    for i in 0..cues.len().min(groups.len()) {
        groups[i] = (0..i)
            .find(|&j| groups[j] == j && cues[j].same_arm(&cues[i]))
            .unwrap_or(i);
        distinct += (groups[i] == i) as usize;
    }
    distinct
}

/// Every configuration of `cues` over `inputs`, each trimmed on the first input: the arm's half
/// once per arm group (`groups` from [`arm_groups`]), into `trace`, then the cabin's half of each
/// configuration of the group; `sink(i, k, output)` receives configuration `i`'s sample `k`.
/// Configurations are visited group by group (in the order of their first member), so a
/// group's members need not be adjacent. Processes `min(inputs.len(), trace.len())` samples;
/// does nothing without inputs.
pub fn run(
    cues: &[Cue],
    groups: &[usize],
    inputs: &[CueInput],
    trace: &mut [ArmSample],
    measures: Measures,
    mut sink: impl FnMut(usize, usize, &CueOutput),
) {
    let n = inputs.len().min(trace.len());
    let (Some(first), trace) = (inputs.first(), &mut trace[..n]) else {
        return;
    };
    let m = cues.len().min(groups.len());
    for lead in 0..m {
        if groups[lead] != lead {
            continue;
        }
        arm_trace(
            &cues[lead],
            &mut CueState::trimmed(&cues[lead], *first),
            inputs,
            trace,
        );
        for i in (lead..m).filter(|&i| groups[i] == lead) {
            debug_assert!(cues[i].same_arm(&cues[lead]));
            let mut st = CueState::trimmed(&cues[i], *first);
            cabin_pass(&cues[i], &mut st, trace, measures, |k, o| sink(i, k, o));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::CueConfig;
    use crate::filters::FilterKind;
    use crate::COLUMNS;

    fn log(n: usize) -> [CueInput; 600] {
        let mut out = [CueInput::SAFE; 600];
        for (k, o) in out.iter_mut().enumerate().take(n) {
            let t = k as f64 * 0.01;
            // Two pulls with the stick leading the G, a fault in the middle.
            let g = 1.0
                + 5.0 * libm::exp(-((t - 2.0) * (t - 2.0)))
                + 3.0 * libm::exp(-((t - 4.5) * (t - 4.5)));
            o.nz_g = if (300..310).contains(&k) { f64::NAN } else { g };
            o.stick_pitch_lbf = 4.0 * (g - 1.0) + 2.0 * libm::sin(t);
        }
        out
    }

    fn configs() -> [CueConfig; 5] {
        // Conditioning on for every filter, so that the arm is shared across filters (under
        // `auto` the paper's filters and the new ones have different arms: tested below).
        let mut base = CueConfig::default();
        base.conditioning.mode = crate::ConditioningMode::On;
        let mut quick_lp2 = base;
        quick_lp2.coham.lp2_natural_freq_rad_s = 2.0;
        let mut fast_tilt = base;
        fast_tilt.filter = FilterKind::CohamSmooth;
        fast_tilt.platform.tilt_rate_max_deg_s *= 0.5;
        let mut other_arm = base;
        other_arm.platform.arm_radius_m = 7.0;
        [
            CueConfig {
                filter: FilterKind::RocketMan,
                ..base
            },
            base,
            quick_lp2,
            fast_tilt,
            other_arm,
        ]
    }

    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits()
    }

    #[test]
    fn batch_equals_step_bit_for_bit() {
        let inputs = log(600);
        let cfgs = configs();
        let cues = cfgs.map(|c| Cue::try_build(&c, 0.01).unwrap());
        let mut groups = [0usize; 5];
        assert_eq!(arm_groups(&cues, &mut groups), 2);
        assert_eq!(groups, [0, 0, 0, 0, 4]);
        for measures in [Measures::All, Measures::Cabin] {
            let mut trace = [rest_sample(&cues[0]); 600];
            let mut references = cues.map(|c| (c, CueState::trimmed(&c, inputs[0])));
            let mut checked = [0usize; 5];
            run(&cues, &groups, &inputs, &mut trace, measures, |i, k, o| {
                let (cue, st) = &mut references[i];
                let r = cue.step(st, inputs[k]);
                assert_eq!(o.flags, r.flags, "config {i} sample {k}");
                for c in COLUMNS.iter() {
                    let (a, b) = ((c.get)(o), (c.get)(&r));
                    if measures == Measures::Cabin && needs_head(c.field) {
                        assert!(a.is_nan());
                    } else {
                        assert!(same(a, b), "config {i} sample {k} {}: {a} vs {b}", c.name);
                    }
                }
                assert_eq!(k, checked[i], "samples in order");
                checked[i] += 1;
            });
            assert_eq!(checked, [600; 5]);
        }
    }

    #[test]
    fn under_auto_conditioning_the_paper_filters_and_the_new_ones_are_two_arms() {
        let cues = FilterKind::ALL.iter().map(|&filter| {
            Cue::try_build(
                &CueConfig {
                    filter,
                    ..CueConfig::default()
                },
                0.01,
            )
            .unwrap()
        });
        let cues: [Cue; 4] = core::array::from_fn({
            let v: [Option<Cue>; 4] = {
                let mut it = cues;
                core::array::from_fn(|_| it.next())
            };
            move |i| v[i].unwrap()
        });
        let mut groups = [0usize; 4];
        assert_eq!(arm_groups(&cues, &mut groups), 2);
        assert_eq!(
            groups,
            [0, 0, 2, 2],
            "rocketman, coham | coham-smooth, predictive"
        );
    }

    #[test]
    fn groups_need_not_be_adjacent_and_signed_zeros_differ() {
        let cfgs = configs();
        // Interleaved arms: each group's trace is computed once, its members visited together.
        let order = [cfgs[4], cfgs[0], cfgs[4], cfgs[1]];
        let cues = order.map(|c| Cue::try_build(&c, 0.01).unwrap());
        let mut groups = [0usize; 4];
        assert_eq!(arm_groups(&cues, &mut groups), 2);
        assert_eq!(groups, [0, 1, 0, 1]);
        let inputs = log(600);
        let mut trace = [rest_sample(&cues[0]); 600];
        let mut visits = [0usize; 4];
        let mut last = usize::MAX;
        let mut switches = 0;
        run(
            &cues,
            &groups,
            &inputs,
            &mut trace,
            Measures::Cabin,
            |i, _, _| {
                visits[i] += 1;
                if i != last {
                    switches += 1;
                    last = i;
                }
            },
        );
        assert_eq!(visits, [600; 4]);
        assert_eq!(switches, 4, "each configuration's samples in one run");
        // A stick law with -0.0 where the other has 0.0 is another arm (bitwise comparison).
        let a = CueConfig::default();
        let mut b = a;
        let (xs, ys) = (a.stick_law.xs(), a.stick_law.ys());
        let mut y2 = [0.0; 16];
        y2[..ys.len()].copy_from_slice(ys);
        let zero = y2
            .iter()
            .position(|y| *y == 0.0)
            .expect("the default stick law has a 0 G point");
        y2[zero] = -0.0;
        b.stick_law = crate::Table::try_new(xs, &y2[..ys.len()], "stick_law").unwrap();
        let (ca, cb) = (
            Cue::try_build(&a, 0.01).unwrap(),
            Cue::try_build(&b, 0.01).unwrap(),
        );
        assert!(ca.same_arm(&ca) && !ca.same_arm(&cb));
    }

    #[test]
    fn measures_follow_the_columns() {
        let by = |name: &str| COLUMNS.iter().find(|c| c.name == name).unwrap();
        assert_eq!(
            Measures::for_columns([by("cabin_rate_deg_s"), by("g_sim_g")]),
            Measures::Cabin
        );
        assert_eq!(
            Measures::for_columns([by("cabin_rate_deg_s"), by("alpha_y_deg_s2")]),
            Measures::All
        );
        let head: usize = COLUMNS.iter().filter(|c| needs_head(c.field)).count();
        assert_eq!(
            head, 9,
            "3 of Holly's accelerations and 6 head-frame columns"
        );
    }
}
