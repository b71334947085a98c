//! The TVS tabular pages (product 61) read as detections. The pages are
//! the only place the product names the storm cell of a detection. The
//! block is pages of 80-character lines (ICD 2620001, the tabular
//! alphanumeric block); what the lines of product 61 say is taken from a
//! real product with detections (radar id 312, 2015-08-02 21:37:42, one
//! TVS and five ETVS; its pages quoted in the source of the wX app,
//! github joshuatee/wX, `WXGLNexradLevel3TVS.kt`), none of the shared
//! products having one:
//!
//! ```text
//!       Radar Id 312   Date/Time  08:02:15/21:37:42   Number of TVS/ETVS    1/  5
//!  Feat  Storm   AZ/RAN  AVGDV  LLDV  MXDV/Hgt   Depth    Base/Top   MXSHR/Hgt
//!  Type    ID   (deg,nm)  (kt)  (kt)  (kt,kft)   (kft)     (kft)     (E-3/s,kft)
//!   TVS    Y5   138/ 33    46    50    79/ 5.6   >16.0  < 2.5/ 18.5    37/ 5.6
//!  ETVS    J8   186/ 46    30    76    76/ 7.9    17.6    7.9/ 25.5    26/ 7.9
//! ```
//!
//! A row is recognised by its first field, `TVS` or `ETVS`; such a row
//! that does not read as 9 fields (type, storm id, az/ran, AVGDV, LLDV,
//! MXDV/Hgt, Depth, Base/Top, MXSHR/Hgt) is an error, not skipped. Only
//! the type, the storm id and the az/ran are used.
use crate::radar::tracks::table::{fields, number, pair};

/// One detection row.
#[derive(Debug, Clone, PartialEq)]
pub struct TvsRow {
    /// `ETVS`, not `TVS`.
    pub elevated: bool,
    /// The SCIT storm cell the detection is in (two characters, `B4`).
    pub storm_id: String,
    pub azimuth_deg: f64,
    pub range_nm: f64,
}

fn storm_id(field: &str) -> Option<String> {
    let ok = (1..=4).contains(&field.len()) && field.bytes().all(|b| b.is_ascii_alphanumeric());
    ok.then(|| field.to_owned())
}

fn row(f: &[String]) -> Option<TvsRow> {
    if f.len() != 9 || !f[3..5].iter().all(|v| number(v).is_some()) {
        return None;
    }
    let (azimuth_deg, range_nm) = pair(&f[2])?;
    Some(TvsRow {
        elevated: f[0] == "ETVS",
        storm_id: storm_id(&f[1])?,
        azimuth_deg,
        range_nm,
    })
}

/// Every detection row of the pages, in order; Err names the line that
/// starts as a row and does not read as one.
pub fn tvs_rows(pages: &[Vec<String>]) -> Result<Vec<TvsRow>, String> {
    let mut out = Vec::new();
    for line in pages.iter().flatten() {
        let f = fields(line);
        if f.first().is_some_and(|t| t == "TVS" || t == "ETVS") {
            out.push(
                row(&f).ok_or_else(|| format!("TVS table row `{}` does not read", line.trim()))?,
            );
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Lines of the real product quoted above (radar id 312, 21:37:42), and
    /// two of its adaptation page, which are not rows.
    #[test]
    fn rows_read_with_their_storm_cell() {
        let page = vec![
            "      Radar Id 312   Date/Time  08:02:15/21:37:42   Number of TVS/ETVS    1/  5 "
                .to_owned(),
            " Feat  Storm   AZ/RAN  AVGDV  LLDV  MXDV/Hgt   Depth    Base/Top   MXSHR/Hgt    "
                .to_owned(),
            " Type    ID   (deg,nm)  (kt)  (kt)  (kt,kft)   (kft)     (kft)     (E-3/s,kft)  "
                .to_owned(),
            "  TVS    Y5   138/ 33    46    50    79/ 5.6   >16.0  < 2.5/ 18.5    37/ 5.6    "
                .to_owned(),
            " ETVS    J8   186/ 46    30    76    76/ 7.9    17.6    7.9/ 25.5    26/ 7.9    "
                .to_owned(),
            "                 TORNADO VORTEX SIGNATURE ADAPTATION PARAMETERS                 "
                .to_owned(),
            "  4.0(km/km).2D Feature Aspect Ratio     20.0(km)..Max Storm Association Dist   "
                .to_owned(),
        ];
        let rows = tvs_rows(&[page]).unwrap();
        assert_eq!(
            rows,
            [
                TvsRow {
                    elevated: false,
                    storm_id: "Y5".into(),
                    azimuth_deg: 138.0,
                    range_nm: 33.0
                },
                TvsRow {
                    elevated: true,
                    storm_id: "J8".into(),
                    azimuth_deg: 186.0,
                    range_nm: 46.0
                },
            ]
        );
    }

    #[test]
    fn a_broken_row_is_an_error() {
        for line in [
            "  TVS    Y5   138/ 33    46    50",
            "  TVS    Y-   138/ 33    46    50    79/ 5.6   >16.0  < 2.5/ 18.5    37/ 5.6",
            "  TVS    Y5   138/ x3    46    50    79/ 5.6   >16.0  < 2.5/ 18.5    37/ 5.6",
        ] {
            let e = tvs_rows(&[vec![line.to_owned()]]).unwrap_err();
            assert!(e.contains("does not read"), "{e}");
        }
    }
}
