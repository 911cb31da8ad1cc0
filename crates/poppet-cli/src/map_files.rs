//! The files of a map folder, as `poppet map`, `poppet merge` and `poppet chart` write them:
//! `study.json` (the study and the shard) and the columns and rows of `map.csv`.

use poppet::sweep::{Attractor, Shard};
use poppet::valve::studies::{MapCell, MapStudy};
use serde::{Deserialize, Serialize};

/// The study file: the study and which shard this folder holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyFile {
    /// The study.
    pub study: MapStudy,
    /// The shard computed in this folder.
    pub shard: Shard,
}

/// One finished grid point.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Grid index.
    pub index: usize,
    /// The CSV fields after the index.
    pub fields: Vec<String>,
    /// Why the point could not be classified, if it could not.
    pub failure: Option<String>,
}

impl Row {
    /// The CSV line, index first, with its newline.
    pub fn line(&self) -> String {
        let mut line = self.index.to_string();
        for f in &self.fields {
            line.push(',');
            line.push_str(f);
        }
        line.push('\n');
        line
    }
}

/// The columns of `map.csv`.
pub fn header(study: &MapStudy) -> Vec<String> {
    let mut h = vec![
        "index".to_string(),
        study.grid.first.name.clone(),
        study.grid.second.name.clone(),
    ];
    for c in [
        "class",
        "period",
        "amplitude",
        "max_impact_velocity",
        "impacts",
        "sticks",
    ] {
        h.push(c.into());
    }
    if study.probe {
        h.push("class_near_equilibrium".into());
        h.push("coexistence".into());
    }
    h
}

fn opt(v: Option<f64>) -> String {
    v.map(|x| x.to_string()).unwrap_or_default()
}

/// The row of a computed cell of `study` (what `map.csv` holds after the index).
pub fn row(study: &MapStudy, cell: &MapCell) -> Row {
    let index = cell.index;
    let (x, y) = cell.at;
    let mut fields = vec![x.to_string(), y.to_string()];
    // A run that failed: its class `failed`, the other columns of the attractor empty (the
    // reason goes to the summary).
    let failed = |f: &mut Vec<String>| {
        f.push("failed".into());
        f.extend(std::iter::repeat_n(String::new(), 5));
    };
    let pr = match &cell.probe {
        Ok(p) => p,
        Err(e) => {
            failed(&mut fields);
            if study.probe {
                fields.extend([String::new(), String::new()]);
            }
            return Row {
                index,
                fields,
                failure: Some(format!("point {index}: {e}")),
            };
        }
    };
    let push = |f: &mut Vec<String>, a: &Attractor| {
        f.push(a.class.name());
        f.push(opt(a.period));
        f.push(a.amplitude.to_string());
        f.push(a.max_impact_velocity.to_string());
        f.push(a.impacts.to_string());
        f.push(a.sticks.to_string());
    };
    let mut failure = None;
    match &pr.far {
        Ok(a) => push(&mut fields, a),
        Err(e) => {
            failed(&mut fields);
            failure = Some(format!("point {index}: {e}"));
        }
    }
    if let Some(near) = &pr.near {
        fields.push(
            near.as_ref()
                .map(|c| c.name())
                .unwrap_or_else(|_| "failed".into()),
        );
        fields.push(pr.coexistence().to_string());
    }
    Row {
        index,
        fields,
        failure,
    }
}
