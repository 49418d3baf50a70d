//! The RSA model's parameters (docs/rsa.md#protocols, #parameters): the protocol strings the
//! page documents parse to their laws, malformed ones are refused naming what is wrong, and
//! `validate` explains every bad point. (Split from `rsa.rs`, which holds the physics.)

use worker::models::rsa::{self, Algorithm, Convention, Protocol, ProtocolSpec, RsaParams};
use worker::models::rsa::{StreamVersion, parse_protocol};

fn params(l: u64, protocol: &str, algorithm: &str, theta_start: f64) -> RsaParams {
    RsaParams {
        lattice: l,
        protocol: protocol.parse().expect("a valid protocol"),
        algorithm: algorithm.parse().expect("a valid algorithm"),
        theta_start,
        convention: Convention::Text,
        stream: StreamVersion::default(),
    }
}

#[test]
fn parser_accepts_documented_forms() {
    let ok = [
        ("const:0.01", Protocol::Constant { p: 0.01 }),
        ("const:0", Protocol::Constant { p: 0.0 }),
        ("  const: 1 ", Protocol::Constant { p: 1.0 }),
        (
            "step:0.05..0.01/0.005@25",
            Protocol::Step {
                from: 0.05,
                to: 0.01,
                steps: 8,
                every: 25.0,
            },
        ),
        (
            "step:0.01..0.05/0.01@1e2",
            Protocol::Step {
                from: 0.01,
                to: 0.05,
                steps: 4,
                every: 100.0,
            },
        ),
        (
            "linear:0.05..0.01@12+0",
            Protocol::Linear {
                from: 0.05,
                to: 0.01,
                t1: 12.0,
                ramp: 0.0,
            },
        ),
        (
            "linear:0.05..0.01@12+2e4",
            Protocol::Linear {
                from: 0.05,
                to: 0.01,
                t1: 12.0,
                ramp: 2e4,
            },
        ),
        (
            "linear:0.05..0.01@1.2e+1+10",
            Protocol::Linear {
                from: 0.05,
                to: 0.01,
                t1: 12.0,
                ramp: 10.0,
            },
        ),
        ("density", Protocol::THESIS_DENSITY),
        (
            "density:-5.915e-2,32.30,6.393",
            Protocol::Density {
                p1: -5.915e-2,
                p2: 32.30,
                lambda: 6.393,
                initial: 0.060,
            },
        ),
        (
            "density:0,1,2,0.1",
            Protocol::Density {
                p1: 0.0,
                p2: 1.0,
                lambda: 2.0,
                initial: 0.1,
            },
        ),
    ];
    for (s, want) in ok {
        assert_eq!(parse_protocol(s), Ok(want), "`{s}`");
        // the canonical form parses back to the same protocol
        let again = parse_protocol(&want.to_string()).unwrap_or_else(|e| panic!("{want}: {e}"));
        assert_eq!(again, want, "round trip of `{s}`");
    }
}

#[test]
fn parser_rejects_malformed_forms() {
    let bad = [
        "",
        "const",
        "const:",
        "const:1.5",
        "const:-0.1",
        "const:nan",
        "const:inf",
        "constant:0.1",
        "step:0.05..0.01/0@10",
        "step:0.05..0.01/-0.005@10",
        "step:0.05..0.05/0.005@10",
        "step:0.05..0.01/0.003@10",
        "step:0.05..0.01/0.005@0",
        "step:0.05..0.01/0.005",
        "step:0.05-0.01/0.005@10",
        "step:0.05..1.5/0.005@10",
        "linear:0.05..0.01@-1+10",
        "linear:0.05..0.01@12+-5",
        "linear:0.05..2@12+5",
        "linear:0.05..0.01@12",
        "density:1,2",
        "density:1,2,3,4,5",
        "density:1,2,x",
        "density:1,2,3,1.5",
    ];
    for s in bad {
        let e = parse_protocol(s).expect_err(&format!("`{s}` should be rejected"));
        assert!(
            e.contains("protocol"),
            "`{s}`: message `{e}` does not name the protocol"
        );
    }
}

#[test]
fn validation_explains_bad_points() {
    let good = params(1000, "const:0.01", "fast", 0.86);
    assert_eq!(rsa::validate(&good), Ok(()));
    let cases = [
        (
            RsaParams {
                lattice: 2,
                ..good.clone()
            },
            "≥ 3",
        ),
        (
            RsaParams {
                theta_start: -0.1,
                ..good.clone()
            },
            "theta_start",
        ),
        (
            RsaParams {
                theta_start: f64::NAN,
                ..good.clone()
            },
            "theta_start",
        ),
    ];
    for (p, needle) in cases {
        let e = rsa::validate(&p).expect_err(&format!("{p:?} should be rejected"));
        assert!(e.contains(needle), "{p:?}: message `{e}` lacks `{needle}`");
    }
    // protocol and algorithm are parsed once, at the edge
    let e = "quick".parse::<Algorithm>().expect_err("no such algorithm");
    assert!(e.contains("algorithm"), "message `{e}` lacks `algorithm`");
    let e = "const:2"
        .parse::<ProtocolSpec>()
        .expect_err("not a probability");
    assert!(
        e.contains("probability"),
        "message `{e}` lacks `probability`"
    );
}
