//! The rules where this engine, the thesis's printed program (appendix 11.1) and the thesis's
//! text (§3) differ, each a point parameter with the engine's present rule as its default, and
//! the presets that set them all (`engine`, `program`, `text`).
//!
//! | rule | `engine` (default) | `program` | `text` |
//! |---|---|---|---|
//! | `lift_move` | along the contact normal, never closer to any other body than to the partner | sideways shove away from the partner, then (if still imminent) a vertical lift checked against the disks above only; off the floor straight up by up to d/2; never off a side wall; the speed left after paying for the height goes into positive v_y (else positive v_x) | as `engine` (the text describes that move) |
//! | `lift_off` | any partner (moving disk, stopped disk, floor, wall) | any | only a stopped disk |
//! | `floor_kick` | disks touching the floor get v_y = 0.1·ξ[%] + v_T | as `engine` | none |
//! | `momentum` | total momentum kept after the tap's kicks | kept | set to zero |
//! | `spin_threshold` | spin below 4·v/d (both codes) | as `engine` | ½Iω² below 1/50 of ½v² (the text's 10⁻⁶ against 5·10⁻⁵) |
//! | `stop_support` | a disk may stop anywhere (all three) | `any` | `any` |
//!
//! `lift_move = stop` is in none of the three: a disk that would be lifted is stopped
//! where it is instead (a lift failure at once), to measure what the lifting procedure costs
//! and what it does to the packing (`figures/tapping/speed_accuracy_rules.md`).
//!
//! `stop_support = contacts` is in none of the three: a disk the speed or rate criterion would
//! stop keeps moving unless it touches the floor, or has two stopped disks (or one and a side
//! wall) within [`SUPPORT_CUTOFF`]·d. (Requiring the two disks to lie below its centre, as
//! the `unsupported` diagnostic counts, does not hold: settles deadlock in inelastic collapse
//! against the stopped disks, N = 300 reaching a 3·10⁶-collision cap with 255 disks moving.)
//! `contacts` does not hold either: its settles grow to millions of collisions and can reach
//! the collision cap, ≈ 170× the CPU at N = 300 (`figures/tapping/rules_support.md`). It stays
//! an option so that the finding can be reproduced.
//!
//! A rule is one field (of [`TapRules`], or for the floor kick its existing magnitude
//! `TapParameters::floor_kick`) and one entry of [`RULES`]; the command line, the config
//! file, the report and the presets all go through that table.

use serde::{Deserialize, Serialize};

/// The floor kick of the program, in velocity per percent of ξ.
pub const PROGRAM_FLOOR_KICK: f64 = 0.1;

/// The text's ratio of the rotational to the translational energy threshold of a stopped
/// disk (10⁻⁶ against 5·10⁻⁵).
pub const TEXT_SPIN_ENERGY_RATIO: f64 = 1e-6 / 5e-5;

/// The reach of a support of `stop_support = contacts`, in diameters (the contact cutoff of
/// the packing observables' default).
pub const SUPPORT_CUTOFF: f64 = 1.04;

macro_rules! rule_enum {
    ($(#[$doc:meta])* $name:ident { $($(#[$vdoc:meta])* $variant:ident = $text:literal),+ $(,)? }) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
        pub enum $name {
            $($(#[$vdoc])* #[serde(rename = $text)] $variant,)+
        }

        impl $name {
            /// The value names, in order (the first is the default).
            pub const NAMES: &'static [&'static str] = &[$($text),+];

            /// The value's name.
            pub fn name(self) -> &'static str {
                match self {
                    $($name::$variant => $text,)+
                }
            }

            /// The value named `s`.
            pub fn parse(s: &str) -> Option<Self> {
                match s {
                    $($text => Some($name::$variant),)+
                    _ => None,
                }
            }
        }
    };
}

rule_enum! {
    /// How a disk is lifted off the partner it keeps hitting.
    LiftMove {
        /// Along the contact normal by at most `lift_max`·d, never ending closer to another
        /// body than to the partner; the speed is scaled down to pay for the height.
        #[default]
        Engine = "engine",
        /// The program's move (see the module doc and the engine's `lift_program`).
        Program = "program",
        /// No move: the disk is stopped where it is (counted as a lift failure). In no preset;
        /// an option to measure what lifting costs and what it changes.
        Stop = "stop",
    }
}

rule_enum! {
    /// Off which partners a disk may be lifted.
    LiftOff {
        /// Any partner: a moving or stopped disk, the floor or a wall (both codes).
        #[default]
        Any = "any",
        /// Only a stopped disk (the text).
        Stopped = "stopped",
    }
}

rule_enum! {
    /// The total momentum after the tap's random kicks.
    Momentum {
        /// Kept as drawn (both codes).
        #[default]
        Kept = "kept",
        /// The mean velocity is subtracted from every disk (the text).
        Zeroed = "zeroed",
    }
}

rule_enum! {
    /// The spin threshold of the speed criterion.
    SpinThreshold {
        /// `stop_spin_factor` × speed threshold / d (both codes: rotational energy 10⁻⁴ at
        /// the full speed threshold).
        #[default]
        Codes = "codes",
        /// ½Iω² below [`TEXT_SPIN_ENERGY_RATIO`] × ½v² of the speed threshold (the text).
        Text = "text",
    }
}

rule_enum! {
    /// Where the speed and rate criteria may stop a disk.
    StopSupport {
        /// Anywhere (every code).
        #[default]
        Any = "any",
        /// Only touching the floor, or two stopped disks (or one and a side wall) within
        /// [`SUPPORT_CUTOFF`]·d; otherwise it keeps moving.
        Contacts = "contacts",
    }
}

rule_enum! {
    /// A whole set of rules.
    Preset {
        /// The engine's present rules.
        #[default]
        Engine = "engine",
        /// The thesis's printed program.
        Program = "program",
        /// The thesis's text.
        Text = "text",
    }
}

/// The rules of [`RULES`] that live in their own field (the floor kick keeps its magnitude in
/// `TapParameters::floor_kick`). `Default` is the engine's present rules; every field has a
/// serde default, so files written before a rule existed read as the present rule.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct TapRules {
    /// See [`LiftMove`].
    #[serde(default)]
    pub lift_move: LiftMove,
    /// See [`LiftOff`].
    #[serde(default)]
    pub lift_off: LiftOff,
    /// See [`Momentum`].
    #[serde(default)]
    pub momentum: Momentum,
    /// See [`SpinThreshold`].
    #[serde(default)]
    pub spin_threshold: SpinThreshold,
    /// See [`StopSupport`].
    #[serde(default)]
    pub stop_support: StopSupport,
}

impl TapRules {
    /// The bytes of these rules in a point's seed key: the first four rules as they were
    /// encoded before `stop_support` existed, and `stop_support` only when it is not the
    /// default — so every point of before keeps its seed.
    pub fn key_bytes(&self) -> Vec<u8> {
        let first = (
            self.lift_move,
            self.lift_off,
            self.momentum,
            self.spin_threshold,
        );
        let mut key = postcard::to_allocvec(&first).expect("rules always serialise");
        if self.stop_support != StopSupport::default() {
            key.extend(postcard::to_allocvec(&self.stop_support).expect("rules always serialise"));
        }
        key
    }
}

/// What the rules read and set: the [`TapRules`] and the floor kick's magnitude of a disk
/// parameter set (`TapParameters` implements it), so that the rules know nothing of the
/// parameters above them.
pub trait RuleSlots {
    /// The rules that live in their own field.
    fn rules(&self) -> &TapRules;
    /// … to set them.
    fn rules_mut(&mut self) -> &mut TapRules;
    /// The floor kick's magnitude (`TapParameters::floor_kick`).
    fn floor_kick(&self) -> f64;
    /// … to set it.
    fn floor_kick_mut(&mut self) -> &mut f64;
}

/// One rule: its name, values, the value each preset gives it, and how it reads and sets the
/// disk parameters.
pub struct Rule {
    /// Name (`lift_move`); flags and files write it with `-` or `_`.
    pub name: &'static str,
    /// One line of help.
    pub help: &'static str,
    /// Its values (the first is the engine's).
    pub values: &'static [&'static str],
    /// Its value under the presets `engine`, `program`, `text`.
    pub presets: [&'static str; 3],
    /// The value in `p` (`custom` for a floor kick that is neither rule's).
    pub get: fn(&dyn RuleSlots) -> &'static str,
    /// Sets the value named by the string; false if no value has that name.
    pub set: fn(&mut dyn RuleSlots, &str) -> bool,
}

fn set_enum<T: Copy>(parse: fn(&str) -> Option<T>, slot: &mut T, v: &str) -> bool {
    parse(v).map(|x| *slot = x).is_some()
}

/// Every rule, in the order the report lists them.
pub const RULES: &[Rule] = &[
    Rule {
        name: "lift_move",
        help: "how a disk is lifted off a partner it keeps hitting (stop, in no preset: not moved \
               but stopped where it is; its cost and effect are in \
               figures/tapping/speed_accuracy_rules.md)",
        values: LiftMove::NAMES,
        presets: ["engine", "program", "engine"],
        get: |p| p.rules().lift_move.name(),
        set: |p, v| set_enum(LiftMove::parse, &mut p.rules_mut().lift_move, v),
    },
    Rule {
        name: "lift_off",
        help: "off which partners a disk may be lifted",
        values: LiftOff::NAMES,
        presets: ["any", "any", "stopped"],
        get: |p| p.rules().lift_off.name(),
        set: |p, v| set_enum(LiftOff::parse, &mut p.rules_mut().lift_off, v),
    },
    Rule {
        name: "floor_kick",
        help: "disks touching the floor get v_y = 0.1·ξ[%] + v_T (program) or a random v_y (none)",
        values: &["program", "none"],
        presets: ["program", "program", "none"],
        get: |p| {
            if p.floor_kick() == PROGRAM_FLOOR_KICK {
                "program"
            } else if p.floor_kick() == 0.0 {
                "none"
            } else {
                "custom"
            }
        },
        set: |p, v| match v {
            "program" => {
                *p.floor_kick_mut() = PROGRAM_FLOOR_KICK;
                true
            }
            "none" => {
                *p.floor_kick_mut() = 0.0;
                true
            }
            _ => false,
        },
    },
    Rule {
        name: "momentum",
        help: "the total momentum after the tap's kicks",
        values: Momentum::NAMES,
        presets: ["kept", "kept", "zeroed"],
        get: |p| p.rules().momentum.name(),
        set: |p, v| set_enum(Momentum::parse, &mut p.rules_mut().momentum, v),
    },
    Rule {
        name: "spin_threshold",
        help: "the spin threshold of the speed criterion",
        values: SpinThreshold::NAMES,
        presets: ["codes", "codes", "text"],
        get: |p| p.rules().spin_threshold.name(),
        set: |p, v| set_enum(SpinThreshold::parse, &mut p.rules_mut().spin_threshold, v),
    },
    Rule {
        name: "stop_support",
        help: "whether the speed and rate criteria may stop a disk only on the floor or with two \
               stopped contacts (contacts does not hold: settles can reach the collision cap)",
        values: StopSupport::NAMES,
        presets: ["any", "any", "any"],
        get: |p| p.rules().stop_support.name(),
        set: |p, v| set_enum(StopSupport::parse, &mut p.rules_mut().stop_support, v),
    },
];

/// The rule named `name` (`-` and `_` alike).
pub fn rule(name: &str) -> Option<&'static Rule> {
    let name = name.replace('-', "_");
    RULES.iter().find(|r| r.name == name)
}

/// The preset a run uses when it names none (`granular run tapping` without `--rules`, a config
/// file without `rules`): the thesis's program, the preset the table-4.2 rerun used
/// (docs/tapping.md#conventions-and-rules). [`crate::models::tapping::TapParameters`]'s own
/// constructors keep the engine's rules, which the engine's tests and golden digests pin.
pub const RUN_DEFAULT: Preset = Preset::Program;

/// Sets every rule to `preset`'s value.
pub fn apply_preset(p: &mut dyn RuleSlots, preset: Preset) {
    let i = preset as usize;
    for r in RULES {
        let ok = (r.set)(p, r.presets[i]);
        debug_assert!(ok, "preset value of {}", r.name);
    }
}

/// Sets rule `name` to `value`; the error names the rule's values.
pub fn set_rule(p: &mut dyn RuleSlots, name: &str, value: &str) -> Result<(), String> {
    let names: Vec<&str> = RULES.iter().map(|r| r.name).collect();
    let r = rule(name).ok_or_else(|| {
        format!(
            "unknown rule '{name}' (rules: {})",
            names.join(", ").replace('_', "-")
        )
    })?;
    if (r.set)(p, value) {
        Ok(())
    } else {
        Err(format!(
            "rule {}: '{value}' is not one of {}",
            r.name.replace('_', "-"),
            r.values.join(", ")
        ))
    }
}

/// Every rule's value in `p`, in [`RULES`] order.
pub fn describe(p: &dyn RuleSlots) -> Vec<(&'static str, &'static str)> {
    RULES.iter().map(|r| (r.name, (r.get)(p))).collect()
}

/// The preset whose values `p` has, if any.
pub fn preset_of(p: &dyn RuleSlots) -> Option<Preset> {
    Preset::NAMES.iter().enumerate().find_map(|(i, name)| {
        RULES
            .iter()
            .all(|r| (r.get)(p) == r.presets[i])
            .then(|| Preset::parse(name).expect("a preset name"))
    })
}

/// A short description for labels, relative to the preset of runs that name none
/// ([`RUN_DEFAULT`]): empty for its rules, `rules=engine` for another preset, else the rules
/// that differ from the default preset's (`lift-off=stopped,momentum=zeroed`).
pub fn label(p: &dyn RuleSlots) -> String {
    match preset_of(p) {
        Some(preset) if preset == RUN_DEFAULT => String::new(),
        Some(preset) => format!("rules={}", preset.name()),
        None => RULES
            .iter()
            .filter(|r| (r.get)(p) != r.presets[RUN_DEFAULT as usize])
            .map(|r| format!("{}={}", r.name.replace('_', "-"), (r.get)(p)))
            .collect::<Vec<_>>()
            .join(","),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::tapping::TapParameters;

    #[test]
    fn presets_round_trip_and_engine_is_the_default() {
        let mut p = TapParameters::type_a();
        assert_eq!(preset_of(&p), Some(Preset::Engine));
        assert_eq!(label(&p), "rules=engine");
        for name in Preset::NAMES {
            let preset = Preset::parse(name).unwrap();
            apply_preset(&mut p, preset);
            assert_eq!(preset_of(&p), Some(preset), "{name}");
        }
        apply_preset(&mut p, Preset::Engine);
        assert_eq!(p, TapParameters::type_a());
        apply_preset(&mut p, RUN_DEFAULT);
        assert_eq!(label(&p), "");
        set_rule(&mut p, "lift-off", "stopped").unwrap();
        assert_eq!(label(&p), "lift-off=stopped");
        assert!(set_rule(&mut p, "lift-off", "never").is_err());
        assert!(set_rule(&mut p, "no-such-rule", "x").is_err());
    }
}
