//! Golden digests: the seed derivation (model keys) and the per-realization sample digests of
//! a few points of every model, pinned: fractional (stream version 1) and RSA (`text`
//! convention) to the values the program produced before the model seam was introduced,
//! fractional's stream version 2 to those of its first version, tapping (`libm` powers) to
//! those of its first version on the seam, tapping's `portable` powers and RSA's `thesis`
//! convention to those of their first versions, tapping's `v2` seed key (observation outside
//! the seed) to its first version; the older tapping points keep `v1`. A refactor that changes any seed or any sample
//! fails here.
//!
//! To print the current values (after a deliberate change of a model's output, which must be
//! said in the commit): `GRANULAR_PRINT_GOLDEN=1 cargo test --release -p granular-worker --test golden -- --nocapture`.

use proto::LogBins;
use worker::models::fractional::{Estimator, FractionalParams, StreamVersion, Switch};
use worker::models::rsa::{Convention, RsaParams, StreamVersion as RsaStream};
use worker::models::tapping::model::{TapStream, TappingParams};
use worker::models::tapping::{Powers, TapParameters};
use worker::models::{ModelSpec, Plan, PointSpec};

fn bins(t_min: f64, t_max: f64, count: u32) -> Option<LogBins> {
    Some(LogBins {
        t_min,
        t_max,
        count,
    })
}

fn points() -> Vec<PointSpec> {
    let frac_in = |gamma: f64, estimator: Estimator, switch: Option<Switch>, stream| {
        ModelSpec::Fractional(FractionalParams {
            gamma,
            estimator,
            switch,
            stream,
            ..FractionalParams::thesis(gamma)
        })
    };
    let frac = |gamma, estimator, switch| frac_in(gamma, estimator, switch, StreamVersion::V1);
    let frac2 = |gamma, estimator, switch| frac_in(gamma, estimator, switch, StreamVersion::V2);
    let rsa_v = |protocol: &str, algorithm: &str, convention, stream| {
        ModelSpec::Rsa(RsaParams {
            lattice: 2000,
            protocol: protocol.parse().expect("valid protocol"),
            algorithm: algorithm.parse().expect("valid algorithm"),
            theta_start: 0.87,
            convention,
            stream,
        })
    };
    let rsa_in = |protocol: &str, algorithm: &str, convention: Convention| {
        rsa_v(protocol, algorithm, convention, RsaStream::V1)
    };
    let rsa = |protocol: &str, algorithm: &str| rsa_in(protocol, algorithm, Convention::Text);
    let rsa2 = |protocol: &str, convention| rsa_v(protocol, "fast", convention, RsaStream::V2);
    let sw = Switch {
        gamma_from: 1.5,
        gamma_to: 3.0 / 7.0,
        t_w: 1e4,
    };
    let tapping_in = |powers, stream| {
        ModelSpec::Tapping(TappingParams {
            disks: TapParameters {
                disks: 150,
                powers,
                ..TapParameters::type_a()
            },
            taps: 2,
            stream,
            ..TappingParams::default()
        })
    };
    let tapping_with = |powers| tapping_in(powers, TapStream::V1);
    let tapping = tapping_with(Powers::Libm);
    let specs = [
        (
            "f-point",
            frac(2.0 / 3.0, Estimator::Point, None),
            bins(1.0, 1e6, 60),
        ),
        (
            "f-thesis",
            frac(1.5, Estimator::Thesis, None),
            bins(1.0, 1e5, 40),
        ),
        (
            "f-switch",
            frac(1.5, Estimator::Point, Some(sw)),
            bins(1.0, 1e6, 50),
        ),
        (
            "r-const-fast",
            rsa("const:0.01", "fast"),
            bins(0.01, 200.0, 30),
        ),
        (
            "r-const-literal",
            rsa("const:0.01", "literal"),
            bins(0.01, 50.0, 20),
        ),
        (
            "r-step",
            rsa("step:0.05..0.01/0.005@10", "fast"),
            bins(0.01, 300.0, 30),
        ),
        (
            "r-linear",
            rsa("linear:0.05..0.01@12+100", "fast"),
            bins(0.01, 300.0, 30),
        ),
        ("t-a150", tapping, None),
        (
            "r-thesis-fast",
            rsa_in("const:0.01", "fast", Convention::Thesis),
            bins(0.01, 200.0, 30),
        ),
        (
            "r-thesis-literal",
            rsa_in("linear:0.05..0.01@12+100", "literal", Convention::Thesis),
            bins(0.01, 50.0, 20),
        ),
        (
            "f2-point",
            frac2(2.0 / 3.0, Estimator::Point, None),
            bins(1.0, 1e6, 60),
        ),
        (
            "f2-thesis",
            frac2(1.5, Estimator::Thesis, None),
            bins(1.0, 1e5, 40),
        ),
        (
            "f2-switch",
            frac2(1.5, Estimator::Point, Some(sw)),
            bins(1.0, 1e6, 50),
        ),
        ("t2-a150", tapping_with(Powers::Portable), None),
        ("t3-a150", tapping_in(Powers::Portable, TapStream::V2), None),
        (
            "r2-thesis-const",
            rsa2("const:0.01", Convention::Thesis),
            bins(0.01, 200.0, 30),
        ),
        (
            "r2-text-const",
            rsa2("const:0.01", Convention::Text),
            bins(0.01, 200.0, 30),
        ),
        (
            "r2-thesis-step",
            rsa2("step:0.05..0.01/0.005@10", Convention::Thesis),
            bins(0.01, 300.0, 30),
        ),
        (
            "r2-thesis-linear",
            rsa2("linear:0.05..0.01@12+100", Convention::Thesis),
            bins(0.01, 300.0, 30),
        ),
        (
            "r2-thesis-density",
            rsa2("density", Convention::Thesis),
            bins(0.01, 300.0, 30),
        ),
    ];
    specs
        .into_iter()
        .map(|(label, model, bins)| PointSpec {
            label: label.into(),
            checkpoint_every: model.default_checkpoint_every(),
            model,
            bins,
            realizations: 3,
        })
        .collect()
}

/// (label, model key, digests of realizations 0, 1, 2).
const GOLDEN: &[(&str, u64, [u64; 3])] = &[
    (
        "f-point",
        0x8cbd053d916c963f,
        [0x0688588734247104, 0x1411c77a7111b60d, 0xadae787c07c880b2],
    ),
    (
        "f-thesis",
        0xa173996518c4a5eb,
        [0x490ca1fa5398dcbd, 0xfa0bc8437eb20c11, 0x1ba65e9302fe3360],
    ),
    (
        "f-switch",
        0xb711cbeb4a8c1ae5,
        [0xb20e07cbfb485c0a, 0xf62c2859f11696c0, 0xdedc229bd8e20d7a],
    ),
    (
        "r-const-fast",
        0xc1e773f38cd331fb,
        [0x610f790972cfd111, 0xb32611d8f1399ad9, 0x05eb34a839462d58],
    ),
    (
        "r-const-literal",
        0xe4b02517fc1fda07,
        [0xd04691dd778a79b8, 0xe4b8c198f33b8559, 0xcd60b6e28cdf7fa8],
    ),
    (
        "r-step",
        0xfbfce987c4cd5182,
        [0x1b121313cb07ce21, 0x4372f299aa83fce6, 0x3e58eda3750e1e51],
    ),
    (
        "r-linear",
        0x0e3d4f2c56f3cb1f,
        [0xa5ae17d4cf3c04c5, 0xe05fce834842b426, 0xbeefa6a77012ce5f],
    ),
    (
        "t-a150",
        0xda696e6f308b160a,
        [0xc6668ac421f21272, 0xd5563cc3e36b7174, 0x25c183a833ce39f8],
    ),
    (
        "r-thesis-fast",
        0xba703705c8ffe737,
        [0x55d160c7752841e5, 0x1affc511893613dd, 0xee91844f2f0e9494],
    ),
    (
        "r-thesis-literal",
        0xadf18e939de0028f,
        [0x449d4501e3182d44, 0x15962194b79132df, 0x3c88ae0e2f0ff7ad],
    ),
    (
        "f2-point",
        0x91c6249e1b8349a7,
        [0x9d9df080c8114bce, 0xab853a9a24e97e72, 0xbb3beea534d8529c],
    ),
    (
        "f2-thesis",
        0x1c138fc91625eaeb,
        [0x6bdfeb590af03a9f, 0x23df5d53a5269ae4, 0xca8a21417cb7461a],
    ),
    (
        "f2-switch",
        0x9f5867cfac11b685,
        [0x706931fe51efdba3, 0x0285ffaafbbe61a2, 0xaf671d3bf3a9893b],
    ),
    (
        "t2-a150",
        0xda696e6f308b160a,
        [0x9dcc5793e7ceb91c, 0x85ad6c2d89135a96, 0x8e65d829a423560b],
    ),
    (
        "t3-a150",
        0x4bafb5a1eea1622d,
        [0x5e89dd481c21cd42, 0x1ee122036b299fa5, 0xba52dedb7de30ad5],
    ),
    (
        "r2-thesis-const",
        0xcc94b3d48ad5df0f,
        [0xa5507dff852bc3a3, 0x48c0aeeaccaa12e7, 0x650eb65e2ab7276b],
    ),
    (
        "r2-text-const",
        0x4f7bffd84addea1b,
        [0x3ba26942c642b480, 0x0e3a20612f6ac9c2, 0x26eb75fd932ca8d9],
    ),
    (
        "r2-thesis-step",
        0xc88e39b90e29138a,
        [0x00e7fc7e505db9d4, 0xf7404204942b8f67, 0xba29f75a78091a45],
    ),
    (
        "r2-thesis-linear",
        0x0b7af830de34d4ab,
        [0xfd409ba124e7e8a6, 0xe850b7cad462b361, 0x5ce29c2b1ac9b1e6],
    ),
    (
        "r2-thesis-density",
        0xb30d798ab9563700,
        [0xdc8e50f6273569e2, 0x1f67f51f851ca40a, 0xc757e280502df7e7],
    ),
];

#[test]
fn model_keys_and_sample_digests_are_unchanged() {
    let plan = Plan {
        master_seed: 2026,
        points: points(),
        traces: false,
    };
    let mut got = Vec::new();
    for (i, p) in plan.points.iter().enumerate() {
        // the seed key (for tapping it leaves out the default rules and the diagnostics
        // flag, which did not exist when these values were pinned)
        let key = p.model.key();
        let mut d = [0u64; 3];
        for (r, slot) in d.iter_mut().enumerate() {
            let mut sink = worker::models::SeriesVec::default();
            *slot = worker::service::run_with_digest(&plan, i, r as u64, &mut sink).expect("runs");
        }
        got.push((p.label.clone(), key, d));
    }
    if std::env::var_os("GRANULAR_PRINT_GOLDEN").is_some() {
        for (l, k, d) in &got {
            println!(
                "    (\"{l}\", {k:#018x}, [{:#018x}, {:#018x}, {:#018x}]),",
                d[0], d[1], d[2]
            );
        }
    }
    assert_eq!(got.len(), GOLDEN.len(), "golden table size");
    // (the child of the test below skips the point whose bits depend on the platform's libm)
    let skip_libm = std::env::var_os(SKIP_LIBM).is_some();
    for ((l, k, d), (gl, gk, gd)) in got.iter().zip(GOLDEN) {
        assert_eq!(l, gl);
        if skip_libm && *l == "t-a150" {
            continue;
        }
        assert_eq!(k, gk, "{l}: model key (seed derivation) changed");
        assert_eq!(d, gd, "{l}: sample digests changed");
    }
}

/// Set in the child of [`portable_points_keep_their_bits_with_the_non_fma_libm`].
const SKIP_LIBM: &str = "GRANULAR_GOLDEN_SKIP_LIBM";

/// The golden test again in a child process whose glibc is told to pick its functions for a
/// processor without FMA, AVX2 or AVX-512 (`GLIBC_TUNABLES`; elsewhere the variable does
/// nothing): every point that does not ask for the platform's libm (all but `t-a150`, whose
/// `libm` powers give other trajectories there) keeps its bits — what lets a realization replay
/// identically on another processor.
#[test]
fn portable_points_keep_their_bits_with_the_non_fma_libm() {
    let out = std::process::Command::new(std::env::current_exe().expect("test executable"))
        .args(["--exact", "model_keys_and_sample_digests_are_unchanged"])
        .env("GLIBC_TUNABLES", "glibc.cpu.hwcaps=-AVX2,-FMA,-AVX512F")
        .env(SKIP_LIBM, "1")
        .output()
        .expect("runs the test executable");
    let log = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{log}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(log.contains("1 passed"), "{log}");
}
