//! Every shared NEXRAD Level-III product decoded and matched, field by
//! field, against MetPy 1.7.1's decode of it (`tests/fixtures/nexrad/
//! metpy/*.json`, see `SOURCES.md`): product code, radar position and
//! height, VCP, message/volume/generation times, the product-dependent
//! metadata MetPy names, every symbology item (positions to 1e-9 km), every
//! graphic item and every tabular page (texts exactly, counts exactly).
//!
//! The decoder's types are rendered in MetPy's shapes here (its packet
//! dictionaries, `reduce_lists` turning one-element lists into scalars), so
//! that the comparison walks MetPy's JSON and names the first field that
//! differs by its JSON pointer. The two agree on all twelve products; no
//! disagreement had to be explained. The same holds for the TVS product
//! built for the tests (`built/KBMX_NTVBMX_201501020205_TVS_B4`, written by
//! `support/tvs_fixture.rs`; MetPy's decode of it made with
//! `built/metpy_decode.py`, which gives the shared products' decodes byte
//! for byte): MetPy reads its packet 12 as a `TVS` at (−95.0, −87.0) km,
//! `num_tvs` 1, and its pages as written.
use serde_json::{Map, Value, json};
use std::path::PathBuf;
use tornado_guard::radar::level3::decode;
use tornado_guard::radar::level3::product::{Packet, Point, Product, SymbolDetail};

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
    "built/KBMX_NTVBMX_201501020205_TVS_B4",
];

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/nexrad")
        .join(name)
}

/// MetPy's naive ISO time.
fn naive(t: time::OffsetDateTime) -> Value {
    let f = time::macros::format_description!("[year]-[month]-[day]T[hour]:[minute]:[second]");
    Value::String(t.format(f).unwrap())
}

/// The metadata MetPy reads from the dependent parameters
/// (`Level3File.prod_spec_map`): 141 halfwords 27, 28, 30; 58 halfword 47;
/// 61 halfwords 47, 48.
fn metadata(p: &Product) -> Value {
    let d = &p.description;
    let mut m = json!({
        "msg_time": naive(p.message.time),
        "vol_time": naive(d.volume_scan_time),
        "prod_time": naive(d.generation_time),
    });
    let extra = match d.product_code {
        141 => json!({"min_ref_thresh": d.dependent[0], "overlap_display_filter": d.dependent[1],
                      "min_strength_rank": d.dependent[2]}),
        58 => json!({"num_storms": d.dependent[3]}),
        61 => json!({"num_tvs": d.dependent[3], "num_etvs": d.dependent[4]}),
        other => panic!("no MetPy metadata for product {other}"),
    };
    for (k, v) in extra.as_object().unwrap() {
        m[k] = v.clone();
    }
    m
}

fn metpy_view(p: &Product) -> Value {
    let layers = |blocks: &Option<Vec<Vec<Packet>>>| -> Value {
        blocks
            .iter()
            .flatten()
            .map(|l| l.iter().map(item).collect::<Vec<_>>())
            .collect()
    };
    json!({
        "product_code": p.description.product_code,
        "radar_lat_deg": p.description.radar_lat_deg,
        "radar_lon_deg": p.description.radar_lon_deg,
        "radar_height_ft": p.description.radar_height_ft,
        "vcp": p.description.vcp,
        "metadata": metadata(p),
        "symbology": layers(&p.symbology),
        "graphic_pages": layers(&p.graphic),
        "tabular_pages": p.tabular.iter().flatten().map(|page| page.join("\n")).collect::<Vec<_>>(),
    })
}

fn xy(p: &Point) -> Value {
    json!([p.x, p.y])
}

/// MetPy's `reduce_lists`: a one-element list becomes its element.
fn reduce(mut m: Map<String, Value>) -> Value {
    for v in m.values_mut() {
        if let Value::Array(a) = v
            && a.len() == 1
        {
            *v = a.pop().unwrap();
        }
    }
    Value::Object(m)
}

fn push(m: &mut Map<String, Value>, key: &str, v: Value) {
    m.entry(key)
        .or_insert_with(|| json!([]))
        .as_array_mut()
        .unwrap()
        .push(v);
}

/// MetPy's `_unpack_packet_special_graphic_symbol` type names.
fn symbol_type(code: u16, feature: Option<u16>) -> &'static str {
    match (code, feature) {
        (20, Some(1)) => "Mesocyclone (ext.)",
        (20, Some(3)) | (3, _) => "Mesocyclone",
        (20, Some(5)) => "TVS (Ext.)",
        (20, Some(6)) => "ETVS (Ext.)",
        (20, Some(7)) | (12, _) => "TVS",
        (20, Some(8)) | (26, _) => "ETVS",
        (20, Some(9)) => "MDA",
        (20, Some(10)) => "MDA (Elev.)",
        (20, Some(11)) => "MDA (Weak)",
        (11, _) => "3D Correlated Shear",
        (13, _) => "Positive Hail",
        (14, _) => "Probable Hail",
        (15, _) => "Storm ID",
        (19, _) => "HDA",
        (25, _) => "STI Circle",
        _ => "Unknown",
    }
}

fn symbols_item(code: u16, symbols: &[tornado_guard::radar::level3::product::Symbol]) -> Value {
    let mut m = Map::new();
    for s in symbols {
        push(&mut m, "x", json!(s.at.x));
        push(&mut m, "y", json!(s.at.y));
        match &s.detail {
            SymbolDetail::Radius { radius } => push(&mut m, "radius", json!(radius)),
            SymbolDetail::StormId { storm_id } => push(&mut m, "id", json!(storm_id)),
            SymbolDetail::Hail {
                poh,
                posh,
                max_size,
            } => {
                push(&mut m, "POH", json!(poh));
                push(&mut m, "POSH", json!(posh));
                push(&mut m, "Max Size", json!(max_size));
            }
            SymbolDetail::PointFeature {
                feature_type,
                radius,
                ..
            } => {
                if let Some(r) = radius {
                    push(&mut m, "radius", json!(r));
                }
                push(&mut m, "type", json!(symbol_type(20, Some(*feature_type))));
            }
            SymbolDetail::Position {} => {}
        }
    }
    if code != 20 {
        m.insert("type".into(), json!(symbol_type(code, None)));
    }
    reduce(m)
}

/// MetPy's `_unpack_packet_special_text_symbol`: each symbol character
/// becomes a key naming what it marks.
fn special_symbol(at: &Point, symbols: &str) -> Value {
    let mut m = Map::new();
    for c in symbols.chars() {
        let key = match c {
            '!' => "past storm position",
            '"' => "current storm position",
            '#' => "forecast storm position",
            '$' => "past MDA position",
            '%' => "forecast MDA position",
            ' ' => continue,
            other => panic!("symbol {other:?} MetPy does not know"),
        };
        m.insert(key.into(), xy(at));
    }
    Value::Object(m)
}

fn item(p: &Packet) -> Value {
    match p {
        Packet::Text {
            color, at, text, ..
        } => {
            json!({"x": at.x, "y": at.y, "color": color, "text": text})
        }
        Packet::SpecialSymbol { at, symbols } => special_symbol(at, symbols),
        Packet::Symbols { code, symbols } => symbols_item(*code, symbols),
        Packet::LinkedVector { color, points, .. } => {
            json!({"vectors": points.iter().map(xy).collect::<Vec<_>>(), "color": color})
        }
        Packet::Vectors {
            color, segments, ..
        } => json!({
            "vectors": segments.iter().map(|[a, b]| json!([a.x, a.y, b.x, b.y])).collect::<Vec<_>>(),
            "color": color,
        }),
        Packet::Scit { packets, .. } => {
            let mut m = Map::new();
            for inner in packets {
                let (key, v) = match (inner, item(inner)) {
                    (Packet::LinkedVector { .. }, v) => ("track", v["vectors"].clone()),
                    (Packet::SpecialSymbol { .. }, v) => ("markers", v),
                    (Packet::Symbols { code: 25, .. }, v) => ("STI Circle", v),
                    (_, v) => ("data", v),
                };
                push(&mut m, key, v);
            }
            reduce(m)
        }
    }
}

/// The first difference between MetPy's value and ours, by JSON pointer.
fn differ(expected: &Value, actual: &Value, at: &str) -> Option<String> {
    match (expected, actual) {
        (Value::Number(e), Value::Number(a)) => {
            if let (Some(e), Some(a)) = (e.as_i64(), a.as_i64()) {
                return (e != a).then(|| format!("{at}: MetPy {e}, decoder {a}"));
            }
            let (e, a) = (e.as_f64().unwrap(), a.as_f64().unwrap());
            ((e - a).abs() > 1e-9).then(|| format!("{at}: MetPy {e}, decoder {a}"))
        }
        (Value::Array(e), Value::Array(a)) => {
            if e.len() != a.len() {
                return Some(format!(
                    "{at}: MetPy has {} items, decoder {}",
                    e.len(),
                    a.len()
                ));
            }
            e.iter()
                .zip(a)
                .enumerate()
                .find_map(|(i, (e, a))| differ(e, a, &format!("{at}/{i}")))
        }
        (Value::Object(e), Value::Object(a)) => {
            let mut ek: Vec<_> = e.keys().collect();
            let mut ak: Vec<_> = a.keys().collect();
            ek.sort();
            ak.sort();
            if ek != ak {
                return Some(format!("{at}: MetPy keys {ek:?}, decoder keys {ak:?}"));
            }
            e.iter()
                .find_map(|(k, v)| differ(v, &a[k], &format!("{at}/{k}")))
        }
        (e, a) => (e != a).then(|| format!("{at}: MetPy {e}, decoder {a}")),
    }
}

#[test]
fn every_shared_product_decodes_as_metpy_reads_it() {
    for name in PRODUCTS {
        let bytes = std::fs::read(fixture(name)).unwrap();
        let product = decode(&bytes).unwrap_or_else(|e| panic!("{name}: {e}"));
        let text = std::fs::read_to_string(fixture(&format!("metpy/{name}.json"))).unwrap();
        let mut expected: Value = serde_json::from_str(&text).unwrap();
        let m = expected.as_object_mut().unwrap();
        m.remove("decoded_by");
        m.remove("symbology_units");
        if let Some(d) = differ(&expected, &metpy_view(&product), "") {
            panic!("{name}: {d}");
        }
    }
}

/// Counts stated by the data's README and the products' own pages: the
/// LOT MDA products hold 25 and 31 circulations (MetPy: one packet 20 each),
/// KOKX's MDA one, KBMX's none; the storm-tracking products as many storm
/// ids (packet 15) as their `num_storms`; both TVS products no detection.
#[test]
fn detection_counts_match_the_products() {
    let count = |name: &str, code: u16| -> usize {
        let p = decode(&std::fs::read(fixture(name)).unwrap()).unwrap();
        p.symbology
            .iter()
            .flatten()
            .flatten()
            .filter(|pk| matches!(pk, Packet::Symbols { code: c, .. } if *c == code))
            .count()
    };
    assert_eq!(count("LOT_NMD_2021_06_21_04_22_17", 20), 25);
    assert_eq!(count("LOT_NMD_2021_06_21_04_27_31", 20), 31);
    assert_eq!(count("KOKX_SDUS31_NMDOKX_201108280702", 20), 1);
    assert_eq!(count("KBMX_SDUS34_NMDBMX_201501020205", 20), 0);
    for (name, storms) in [
        ("TBW_NST_2021_04_19_19_02", 24),
        ("KOKX_SDUS31_NSTOKX_201108280702", 84),
        ("KBMX_SDUS34_NSTBMX_201501020205", 13),
        ("JAX_NST_2021_04_11_19_37_00", 7),
        ("SRX_NST_2021_03_25_02_54_45", 28),
        ("KDGX_NST_2022_01_16_09_31", 8),
    ] {
        let p = decode(&std::fs::read(fixture(name)).unwrap()).unwrap();
        assert_eq!(p.description.dependent[3], storms, "{name}");
        assert_eq!(count(name, 15), storms as usize, "{name}");
    }
    for name in [
        "KOKX_SDUS61_NTVOKX_201108280702",
        "KBMX_SDUS64_NTVBMX_201501020205",
    ] {
        let p = decode(&std::fs::read(fixture(name)).unwrap()).unwrap();
        assert_eq!(
            (p.description.dependent[3], p.description.dependent[4]),
            (0, 0)
        );
        assert!(p.symbology.is_none(), "{name}");
    }
}

/// The comparison can fail: a circulation moved by 1/4 km, a text changed
/// by one character and a missing item are each found, by pointer.
#[test]
fn the_comparison_finds_each_kind_of_difference() {
    let name = "LOT_NMD_2021_06_21_04_22_17";
    let product = decode(&std::fs::read(fixture(name)).unwrap()).unwrap();
    let ours = metpy_view(&product);
    let mut moved = ours.clone();
    moved["symbology"][0][0]["x"] = json!(104.75 + 0.25);
    assert_eq!(
        differ(&moved, &ours, "").unwrap(),
        "/symbology/0/0/x: MetPy 105, decoder 104.75"
    );
    let mut retitled = ours.clone();
    retitled["symbology"][0][1]["text"] = json!("358 ");
    assert!(
        differ(&retitled, &ours, "")
            .unwrap()
            .starts_with("/symbology/0/1/text")
    );
    let mut shorter = ours.clone();
    shorter["tabular_pages"].as_array_mut().unwrap().pop();
    assert!(
        differ(&shorter, &ours, "")
            .unwrap()
            .starts_with("/tabular_pages: MetPy has")
    );
}
