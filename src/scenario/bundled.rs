//! The scenarios shipped in `assets/scenarios/`, compiled into the binary.

/// (name, TOML text) of every bundled scenario.
pub const BUNDLED: &[(&str, &str)] = &[
    (
        "paper-set1",
        include_str!("../../assets/scenarios/paper-set1.toml"),
    ),
    (
        "paper-set2",
        include_str!("../../assets/scenarios/paper-set2.toml"),
    ),
    (
        "paper-set3",
        include_str!("../../assets/scenarios/paper-set3.toml"),
    ),
    (
        "paper-set4",
        include_str!("../../assets/scenarios/paper-set4.toml"),
    ),
    (
        "paper-set5",
        include_str!("../../assets/scenarios/paper-set5.toml"),
    ),
    (
        "paper-set6",
        include_str!("../../assets/scenarios/paper-set6.toml"),
    ),
    (
        "steer-3d",
        include_str!("../../assets/scenarios/steer-3d.toml"),
    ),
    (
        "avoid-obstacles",
        include_str!("../../assets/scenarios/avoid-obstacles.toml"),
    ),
    (
        "obstacle-field",
        include_str!("../../assets/scenarios/obstacle-field.toml"),
    ),
    (
        "paper-set1-physics",
        include_str!("../../assets/scenarios/paper-set1-physics.toml"),
    ),
    (
        "paper-set2-physics",
        include_str!("../../assets/scenarios/paper-set2-physics.toml"),
    ),
    (
        "paper-set3-physics",
        include_str!("../../assets/scenarios/paper-set3-physics.toml"),
    ),
    (
        "paper-set4-physics",
        include_str!("../../assets/scenarios/paper-set4-physics.toml"),
    ),
    (
        "paper-set5-physics",
        include_str!("../../assets/scenarios/paper-set5-physics.toml"),
    ),
    (
        "paper-set6-physics",
        include_str!("../../assets/scenarios/paper-set6-physics.toml"),
    ),
    (
        "teaching",
        include_str!("../../assets/scenarios/teaching.toml"),
    ),
    (
        "teaching-physics",
        include_str!("../../assets/scenarios/teaching-physics.toml"),
    ),
    (
        "clinician-varying-speed",
        include_str!("../../assets/scenarios/clinician-varying-speed.toml"),
    ),
];

/// The TOML text of a bundled scenario.
pub fn bundled(name: &str) -> Option<&'static str> {
    BUNDLED.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// Names of all bundled scenarios.
pub fn bundled_names() -> Vec<&'static str> {
    BUNDLED.iter().map(|(n, _)| *n).collect()
}
