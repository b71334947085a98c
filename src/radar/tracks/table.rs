//! The MDA tabular pages (product 141) read as circulations. The pages are
//! the only place the product gives a circulation's strength rank,
//! rotational velocities, TVS flag and motion; their layout is that of the
//! shared products (KLOT 2021, KOKX 2011):
//!
//! ```text
//!  CIRC  AZRAN   SR STM |-LOW LEVEL-|  |--DEPTH--|  |-MAX RV-| TVS  MOTION   MSI
//!   ID   deg/nm     ID  RV   DV  BASE  kft STMREL%  kft    kts     deg/kts
//!  759  235/ 98  9  O3  38   48  <11   >19  100      16     58  N  033/ 39  4421
//!  265  055/ 30  5L T4  37   27  < 2   > 6   30       2     37  N  322/ 32  3980
//! ```
//!
//! A row is recognised by its first two fields (a number, an az/range);
//! such a row that does not read as 13 or 14 fields is an error, not
//! skipped.

/// One circulation row.
#[derive(Debug, Clone, PartialEq)]
pub struct MdaRow {
    pub id: String,
    pub azimuth_deg: f64,
    pub range_nm: f64,
    /// Strength rank 1–25 (a trailing `L`, low-topped, is dropped).
    pub strength_rank: u8,
    pub storm_id: String,
    /// Low-level rotational velocity, knots.
    pub low_level_rv_kt: f64,
    /// Maximum rotational velocity in the circulation's depth, knots.
    pub max_rv_kt: f64,
    /// The TVS column is not `N`.
    pub tvs: bool,
    /// MOTION: direction the circulation comes from (degrees) and speed
    /// (knots); blank when the MDA has no motion for it.
    pub motion: Option<(f64, f64)>,
}

/// Fields of a row: `/`, `<` and `>` joined to what follows them.
pub(super) fn fields(line: &str) -> Vec<String> {
    let mut s = line.to_owned();
    for mark in ["/", "<", ">"] {
        while s.contains(&format!("{mark} ")) {
            s = s.replace(&format!("{mark} "), mark);
        }
    }
    s.split_ascii_whitespace().map(str::to_owned).collect()
}

pub(super) fn number(field: &str) -> Option<f64> {
    field
        .trim_start_matches(['<', '>'])
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
}

pub(super) fn pair(field: &str) -> Option<(f64, f64)> {
    let (a, b) = field.split_once('/')?;
    Some((number(a)?, number(b)?))
}

fn is_row(f: &[String]) -> bool {
    f.len() >= 2 && f[0].bytes().all(|b| b.is_ascii_digit()) && pair(&f[1]).is_some()
}

fn row(f: &[String]) -> Option<MdaRow> {
    let motion = match f.len() {
        13 => None,
        14 => Some(pair(&f[12])?),
        _ => return None,
    };
    let (azimuth_deg, range_nm) = pair(&f[1])?;
    Some(MdaRow {
        id: f[0].clone(),
        azimuth_deg,
        range_nm,
        strength_rank: f[2].trim_end_matches('L').parse().ok()?,
        storm_id: f[3].clone(),
        low_level_rv_kt: number(&f[4])?,
        max_rv_kt: number(&f[10])?,
        tvs: f[11] != "N",
        motion,
    })
}

/// Every circulation row of the pages, in order; Err names the line that
/// looks like a row and does not read as one.
pub fn mda_rows(pages: &[Vec<String>]) -> Result<Vec<MdaRow>, String> {
    let mut out = Vec::new();
    for line in pages.iter().flatten() {
        let f = fields(line);
        if is_row(&f) {
            out.push(
                row(&f).ok_or_else(|| format!("MDA table row `{}` does not read", line.trim()))?,
            );
        }
    }
    Ok(out)
}

/// The page header's average motion, `Avg dir/spd: 281/ 24` (from-direction
/// degrees, knots), of the first page that has one.
pub fn average_motion(pages: &[Vec<String>]) -> Option<(f64, f64)> {
    pages.iter().flatten().find_map(|line| {
        let (_, rest) = line.split_once("Avg dir/spd:")?;
        pair(&fields(rest).join(""))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows of the KLOT 04:27:31 product's first page, as the product
    /// prints them.
    #[test]
    fn rows_read_with_and_without_motion() {
        let page = vec![
            " CIRC  AZRAN   SR STM |-LOW LEVEL-|  |--DEPTH--|  |-MAX RV-| TVS  MOTION   MSI  "
                .to_owned(),
            " 786  054/111  9  E3  43   57  <14   >22  100      19     60  N           5786  "
                .to_owned(),
            " 265  055/ 30  5L T4  37   27  < 2   > 6   30       2     37  N  322/ 32  3980  "
                .to_owned(),
            "     RADAR ID: 337     DATE: 06/21/2021   TIME: 04:27:31   Avg dir/spd: 276/ 26 "
                .to_owned(),
        ];
        let rows = mda_rows(std::slice::from_ref(&page)).unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!(
            (rows[0].id.as_str(), rows[0].azimuth_deg, rows[0].range_nm),
            ("786", 54.0, 111.0)
        );
        assert_eq!(
            (rows[0].strength_rank, rows[0].max_rv_kt, rows[0].motion),
            (9, 60.0, None)
        );
        assert_eq!((rows[1].strength_rank, rows[1].low_level_rv_kt), (5, 37.0));
        assert_eq!(rows[1].motion, Some((322.0, 32.0)));
        assert!(!rows[1].tvs);
        assert_eq!(average_motion(&[page]), Some((276.0, 26.0)));
    }

    #[test]
    fn a_broken_row_is_an_error() {
        let page = vec![" 786  054/111  9  E3  43   57".to_owned()];
        assert!(mda_rows(&[page]).unwrap_err().contains("786"));
    }
}
