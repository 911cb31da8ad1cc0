//! The files of a map folder, as `poppet map`, `poppet merge` and `poppet chart` write them:
//! `study.json` (the study and the shard) and the columns and rows of `map.csv`.

use crate::error::CliResult;
use crate::output::{prepare_dir, write_json};
use poppet::sweep::{Attractor, Shard, Sink};
use poppet::valve::studies::{MapCell, MapStudy};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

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

/// Checks the values of a `map.csv` row (index, the two axis values, then the columns of
/// [`header`]): a class poppet names, finite numbers where a number stands, the near class
/// and coexistence mark of a probed map. A forged or corrupted row is refused, never merged.
pub fn check_row(row: &str) -> Result<(), String> {
    let f: Vec<&str> = row.split(',').collect();
    if f.len() != 9 && f.len() != 11 {
        return Err(format!("{} columns", f.len()));
    }
    let class = |c: &str| c == "failed" || poppet::sweep::Class::parse(c).is_some();
    let number = |c: &str, what: &str| -> Result<f64, String> {
        c.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("{what} '{c}' is not a finite number"))
    };
    number(f[1], "axis value")?;
    number(f[2], "axis value")?;
    if !class(f[3]) {
        return Err(format!("unknown class '{}'", f[3]));
    }
    if f[3] == "failed" {
        if f[4..9].iter().any(|c| !c.is_empty()) {
            return Err("a failed point with values".into());
        }
    } else {
        if !f[4].is_empty() && number(f[4], "period")? <= 0.0 {
            return Err(format!("period '{}' is not positive", f[4]));
        }
        for (c, what) in [(f[5], "amplitude"), (f[6], "impact velocity")] {
            if number(c, what)? < 0.0 {
                return Err(format!("{what} '{c}' is negative"));
            }
        }
        for (c, what) in [(f[7], "impacts"), (f[8], "sticks")] {
            c.parse::<u64>()
                .map_err(|_| format!("{what} '{c}' is not a count"))?;
        }
    }
    // A point that could not be set up at all has no near class either.
    let unset = f[3] == "failed" && f.len() == 11 && f[9].is_empty() && f[10].is_empty();
    if f.len() == 11 && !unset {
        if !class(f[9]) {
            return Err(format!("unknown class '{}' near the equilibrium", f[9]));
        }
        if f[10] != "true" && f[10] != "false" {
            return Err(format!("coexistence '{}' is not true or false", f[10]));
        }
    }
    Ok(())
}

/// A whole map written into a fresh folder as `poppet map` writes one (`study.json`, `map.csv`
/// in grid order), cell by cell as the cells are computed (`poppet chart`'s map).
pub struct MapFolder {
    study: MapStudy,
    out: std::io::BufWriter<std::fs::File>,
    path: PathBuf,
}

impl MapFolder {
    /// Starts the folder `dir` of `study`: `study.json`, and `map.csv` being written.
    pub fn create(dir: &Path, study: &MapStudy) -> CliResult<MapFolder> {
        prepare_dir(dir)?;
        let file = StudyFile {
            study: study.clone(),
            shard: Shard::ALL,
        };
        write_json(&dir.join("study.json"), &file)?;
        let path = dir.join("map.csv");
        let part = path.with_extension("csv.part");
        let mut out = std::io::BufWriter::new(std::fs::File::create(&part)?);
        writeln!(out, "{}", header(study).join(","))?;
        Ok(MapFolder {
            study: study.clone(),
            out,
            path,
        })
    }

    /// Puts the complete `map.csv` in place.
    pub fn finish(mut self) -> CliResult<()> {
        self.out.flush()?;
        std::fs::rename(self.path.with_extension("csv.part"), &self.path)?;
        Ok(())
    }
}

impl Sink<MapCell> for MapFolder {
    fn put(&mut self, _: usize, cell: MapCell) -> Result<(), poppet::Error> {
        let line = row(&self.study, &cell).line();
        self.out
            .write_all(line.as_bytes())
            .map_err(|e| poppet::Error::Output(format!("{}: {e}", self.path.display())))
    }
}
