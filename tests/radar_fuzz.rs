//! The decoder against damaged products: the twelve shared products
//! (`tests/fixtures/nexrad/`) and the TVS product built from one of them
//! (`built/`, `support/tvs_fixture.rs`) with bytes flipped, inserted and deleted,
//! length and offset fields corrupted, and cut short. Whatever the bytes,
//! `decode` returns (no panic, no allocation beyond the bytes it has: a
//! length is checked against what remains before anything is allocated for
//! it), and every failure names its block and a byte offset within (or
//! just past) the damaged file. What still decodes goes through the
//! mapping to tracks, alone and with a storm-tracking companion, which
//! must not panic either.
use proptest::prelude::*;
use tornado_guard::radar::level3::{MAX_UNCOMPRESSED_BYTES, decode};

const PRODUCTS: [&str; 13] = [
    "JAX_NST_2021_04_11_19_37_00",
    "KBMX_SDUS34_NMDBMX_201501020205",
    "KBMX_SDUS34_NSTBMX_201501020205",
    "KBMX_SDUS64_NTVBMX_201501020205",
    "KDGX_NST_2022_01_16_09_31",
    "KOKX_SDUS31_NMDOKX_201108280702",
    "KOKX_SDUS31_NSTOKX_201108280702",
    "KOKX_SDUS61_NTVOKX_201108280702",
    "LOT_NMD_2021_06_21_04_22_17",
    "LOT_NMD_2021_06_21_04_27_31",
    "SRX_NST_2021_03_25_02_54_45",
    "TBW_NST_2021_04_19_19_02",
    // The TVS product with a detection built for the tests
    // (`support/tvs_fixture.rs`), mapped with and without its companion.
    "built/KBMX_NTVBMX_201501020205_TVS_B4",
];

fn products() -> &'static Vec<Vec<u8>> {
    static P: std::sync::OnceLock<Vec<Vec<u8>>> = std::sync::OnceLock::new();
    P.get_or_init(|| {
        PRODUCTS
            .iter()
            .map(|n| {
                let path = format!("{}/tests/fixtures/nexrad/{n}", env!("CARGO_MANIFEST_DIR"));
                std::fs::read(path).unwrap()
            })
            .collect()
    })
}

/// One damage to a product. Positions are fractions of the file length so
/// that every product is hit everywhere.
#[derive(Debug, Clone)]
enum Damage {
    Flip {
        at: f64,
        bits: u8,
    },
    Insert {
        at: f64,
        bytes: Vec<u8>,
    },
    Delete {
        at: f64,
        len: usize,
    },
    /// A 16- or 32-bit big-endian field overwritten: the lengths, counts
    /// and offsets of the format are such fields.
    Field {
        at: f64,
        wide: bool,
        value: u32,
    },
    Truncate {
        at: f64,
    },
}

fn damage() -> impl Strategy<Value = Damage> {
    let at = 0.0..1.0f64;
    prop_oneof![
        (at.clone(), 1..=255u8).prop_map(|(at, bits)| Damage::Flip { at, bits }),
        (at.clone(), prop::collection::vec(any::<u8>(), 1..8))
            .prop_map(|(at, bytes)| Damage::Insert { at, bytes }),
        (at.clone(), 1..16usize).prop_map(|(at, len)| Damage::Delete { at, len }),
        (
            at.clone(),
            any::<bool>(),
            prop_oneof![
                Just(0u32),
                Just(1),
                Just(0xFFFF),
                Just(0x7FFF_FFFF),
                Just(u32::MAX),
                any::<u32>()
            ]
        )
            .prop_map(|(at, wide, value)| Damage::Field { at, wide, value }),
        at.prop_map(|at| Damage::Truncate { at }),
    ]
}

fn place(at: f64, len: usize) -> usize {
    ((at * len as f64) as usize).min(len.saturating_sub(1))
}

fn apply(bytes: &mut Vec<u8>, d: &Damage) {
    let n = bytes.len();
    if n == 0 {
        return;
    }
    match d {
        Damage::Flip { at, bits } => bytes[place(*at, n)] ^= bits,
        Damage::Insert { at, bytes: b } => {
            let i = place(*at, n);
            bytes.splice(i..i, b.iter().copied());
        }
        Damage::Delete { at, len } => {
            let i = place(*at, n);
            bytes.drain(i..(i + len).min(n));
        }
        Damage::Field { at, wide, value } => {
            let i = place(*at, n) & !1;
            let v = value.to_be_bytes();
            let field: &[u8] = if *wide { &v } else { &v[2..] };
            for (k, b) in field.iter().enumerate() {
                if let Some(x) = bytes.get_mut(i + k) {
                    *x = *b;
                }
            }
        }
        Damage::Truncate { at } => bytes.truncate(place(*at, n)),
    }
}

/// The decoded, undamaged product `name`.
fn decoded(name: &str) -> &'static tornado_guard::radar::level3::product::Product {
    static P: std::sync::OnceLock<Vec<tornado_guard::radar::level3::product::Product>> =
        std::sync::OnceLock::new();
    let all = P.get_or_init(|| products().iter().map(|b| decode(b).unwrap()).collect());
    &all[PRODUCTS.iter().position(|n| *n == name).unwrap()]
}

/// Every track a mapping made is valid (a scan or an error, never a panic).
fn valid(
    scan: Result<tornado_guard::radar::tracks::scan::Scan, impl std::fmt::Debug>,
) -> Result<(), TestCaseError> {
    for t in scan.iter().flat_map(|s| &s.tracks) {
        prop_assert!(t.validate().is_ok(), "{t:?}");
    }
    Ok(())
}

fn check(bytes: &[u8]) -> Result<(), TestCaseError> {
    use tornado_guard::radar::tracks::{scan, scan_of};
    let decoded_product = decode(bytes);
    if let Ok(product) = &decoded_product {
        // The mapping takes whatever decodes, alone and with a storm-tracking
        // companion: a damaged product with the real KBMX one, a damaged
        // storm-tracking product as the companion of the built KBMX TVS
        // product (whose TVS is in its cell B4).
        let config = Default::default();
        valid(scan(product, &config))?;
        let sti = decoded("KBMX_SDUS34_NSTBMX_201501020205");
        let tvs = decoded("built/KBMX_NTVBMX_201501020205_TVS_B4");
        if product.description.product_code == 58 {
            valid(scan_of(tvs, Some(product), &config))?;
        } else {
            valid(scan_of(product, Some(sti), &config))?;
        }
    }
    let decoded = decoded_product;
    if let Err(e) = decoded {
        let limit = if e.decompressed {
            MAX_UNCOMPRESSED_BYTES + 120
        } else {
            bytes.len()
        };
        prop_assert!(e.offset <= limit, "{e} is beyond the {limit} bytes");
        let text = e.to_string();
        prop_assert!(text.contains(&format!(" {}: ", e.offset)), "{text}");
        prop_assert!(!e.reason.is_empty());
    }
    Ok(())
}

proptest! {
    // 13 000 damaged products (13 × 1 000): each decode takes microseconds.
    #![proptest_config(ProptestConfig { cases: 13_000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn damaged_products_are_errors_never_panics(
        which in 0..PRODUCTS.len(),
        damages in prop::collection::vec(damage(), 1..4),
    ) {
        let mut bytes = products()[which].clone();
        for d in &damages {
            apply(&mut bytes, d);
        }
        check(&bytes)?;
    }
}

/// Every prefix of every product (all cut points, 85 412 in all): the
/// whole product decodes, each shorter one is an error naming an offset no
/// further than its end, and none panics.
#[test]
fn every_truncation_is_an_error_at_or_before_the_cut() {
    for (name, bytes) in PRODUCTS.iter().zip(products()) {
        decode(bytes).unwrap_or_else(|e| panic!("{name}: {e}"));
        for cut in 0..bytes.len() {
            let e = decode(&bytes[..cut]).expect_err(&format!("{name} cut at {cut} decoded"));
            assert!(e.offset <= cut, "{name} cut at {cut}: {e}");
        }
    }
}
