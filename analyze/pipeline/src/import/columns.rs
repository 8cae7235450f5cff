//! Column names: the `--columns` list, the header-name aliases (`acc_x` -> `ax`), header
//! detection, and the resolved layout ([`ColumnMap`]) the row parser uses.
//!
//! Canonical names: `t` (time), `n` (sample index), `ax ay az`, `gx gy gz`, `mx my mz`,
//! `temp`, `label`, and `_` (ignore). A header name is matched after lowercasing, dropping a
//! unit in brackets (`acc_x [m/s^2]`) and removing every character that is not a letter or a
//! digit; see [`Column::from_name`] for the accepted spellings.

use super::error::ImportError;

/// What one column of the file holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Column {
    /// Time stamp (unit from `--time-unit`).
    Time,
    /// Sample index / frame counter (time = index / `--rate`; gaps show as drops).
    Index,
    /// Accelerometer axis 0..3.
    Accel(u8),
    /// Gyroscope axis 0..3.
    Gyro(u8),
    /// Magnetometer axis 0..3.
    Mag(u8),
    /// Temperature, deg C.
    Temp,
    /// Segment label.
    Label,
    /// Ignored.
    Ignore,
}

const AXES: [char; 3] = ['x', 'y', 'z'];

impl Column {
    /// The canonical name (`ax`, `t`, `_`, ...).
    pub fn name(self) -> String {
        match self {
            Self::Time => "t".into(),
            Self::Index => "n".into(),
            Self::Accel(i) => format!("a{}", AXES[i as usize]),
            Self::Gyro(i) => format!("g{}", AXES[i as usize]),
            Self::Mag(i) => format!("m{}", AXES[i as usize]),
            Self::Temp => "temp".into(),
            Self::Label => "label".into(),
            Self::Ignore => "_".into(),
        }
    }

    /// Maps a column name (canonical or a common header spelling) to a column, or `None`.
    ///
    /// Accepted after normalisation (lowercase, letters and digits only):
    /// - time: `t`, `time`, `timestamp`, `stamp`, `ts`, `times`, `timems`, `timeus`, `timens`
    ///   (and `t`/`timestamp`/`stamp` with an `s`/`ms`/`us`/`ns` suffix);
    /// - index: `n`, `nsamples`, `samples`, `sample`, `sampleindex`, `index`, `idx`, `counter`,
    ///   `seq`, `frame`;
    /// - accelerometer `x`: `ax`, `accx`, `accelx`, `accelerationx`, `accelerometerx`,
    ///   `linearaccelerationx` (same for `y`, `z`);
    /// - gyroscope `x`: `gx`, `gyrx`, `gyrox`, `gyroscopex`, `angularvelocityx`, `wx`,
    ///   `omegax`;
    /// - magnetometer `x`: `mx`, `magx`, `magnetometerx`, `magneticfieldx`;
    /// - temperature: `temp`, `temperature`, `tempc`, `temperaturec`;
    /// - label: `label`, `part`, `pose`, `segment`, `section`, `phase`, `annotation`;
    /// - `_`, `ignore`, `skip`: ignored.
    ///
    /// A sensor or temperature name may end in a unit (`gyro_x_dps`, `acc_z_mps2`,
    /// `temp_degC`); the unit is *not* taken from it: say it with `--accel-unit` etc.
    pub fn from_name(name: &str) -> Option<Self> {
        let raw = name.trim();
        if raw == "_" {
            return Some(Self::Ignore);
        }
        let n = normalize(raw);
        if let Some(c) = Self::from_normalized(&n) {
            return Some(c);
        }
        // `gyro_x_dps`, `acc_x_mps2`, `temp_degc`: a unit suffix after a sensor column name.
        // (The unit itself still comes from the options, not from the name.)
        UNIT_SUFFIXES.iter().find_map(|suffix| {
            let stem = n.strip_suffix(suffix).filter(|s| !s.is_empty())?;
            Self::from_normalized(stem).filter(|c| {
                matches!(
                    c,
                    Self::Accel(_) | Self::Gyro(_) | Self::Mag(_) | Self::Temp
                )
            })
        })
    }

    fn from_normalized(n: &str) -> Option<Self> {
        let col = match n {
            "t" | "time" | "timestamp" | "stamp" => Self::Time,
            _ if super::units::time_unit_from_suffix(n).is_some() => Self::Time,
            "n" | "nsamples" | "samples" | "sample" | "sampleindex" | "index" | "idx"
            | "counter" | "seq" | "frame" => Self::Index,
            "temp" | "temperature" | "tempc" | "temperaturec" => Self::Temp,
            "label" | "part" | "pose" | "segment" | "section" | "phase" | "annotation" => {
                Self::Label
            }
            "ignore" | "skip" => Self::Ignore,
            _ => {
                let (stem, axis) = n.split_at(n.len().checked_sub(1)?);
                let axis = AXES.iter().position(|c| c.to_string() == axis)? as u8;
                match stem {
                    "a" | "acc" | "accel" | "acceleration" | "accelerometer"
                    | "linearacceleration" => Self::Accel(axis),
                    "g" | "gyr" | "gyro" | "gyroscope" | "angularvelocity" | "w" | "omega" => {
                        Self::Gyro(axis)
                    }
                    "m" | "mag" | "magnetometer" | "magneticfield" => Self::Mag(axis),
                    _ => return None,
                }
            }
        };
        Some(col)
    }
}

/// Unit suffixes accepted after a sensor column's name (normalised spelling).
const UNIT_SUFFIXES: [&str; 16] = [
    "dps", "degs", "degps", "rads", "radps", "mps2", "ms2", "mss", "g", "ut", "nt", "gauss", "mg",
    "degc", "c", "raw",
];

/// Lowercase, without a bracketed unit, letters and digits only.
pub fn normalize(name: &str) -> String {
    let name = name.split(['[', '(']).next().unwrap_or(name);
    name.chars()
        .filter(char::is_ascii_alphanumeric)
        .map(|c| c.to_ascii_lowercase())
        .collect()
}

/// Parses `--columns` (comma separated, canonical names or aliases).
pub fn parse_column_list(list: &str) -> Result<Vec<Column>, ImportError> {
    let cols = list
        .split(',')
        .map(|name| {
            Column::from_name(name).ok_or_else(|| {
                ImportError::usage(format!(
                    "--columns: unknown column name {:?}; expected t, n, ax, ay, az, gx, gy, gz, \
                     mx, my, mz, temp, label or _ (to ignore a column)",
                    name.trim()
                ))
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(cols)
}

/// The file's columns resolved to field indices.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct ColumnMap {
    /// One entry per field of a row, in order.
    pub columns: Vec<Column>,
    /// Field index of the time column.
    pub time: Option<usize>,
    /// Field index of the sample-index column.
    pub index: Option<usize>,
    /// Field indices of ax, ay, az (all or none).
    pub accel: Option<[usize; 3]>,
    /// Field indices of gx, gy, gz (all or none).
    pub gyro: Option<[usize; 3]>,
    /// Field indices of mx, my, mz (all or none).
    pub mag: Option<[usize; 3]>,
    /// Field index of the temperature column.
    pub temp: Option<usize>,
    /// Field index of the label column.
    pub label: Option<usize>,
}

impl ColumnMap {
    /// Resolves and checks a column list: no duplicates, complete axis triples, at least the
    /// accelerometer or the gyroscope, not both a time and an index column.
    pub fn new(columns: Vec<Column>) -> Result<Self, ImportError> {
        let mut m = Self::default();
        let mut seen = std::collections::BTreeSet::new();
        let mut acc = [None; 3];
        let mut gyr = [None; 3];
        let mut mag = [None; 3];
        for (i, &c) in columns.iter().enumerate() {
            if c != Column::Ignore && !seen.insert(c) {
                return Err(ImportError::usage(format!(
                    "column {:?} appears twice (fields {} and {})",
                    c.name(),
                    columns.iter().position(|&x| x == c).map_or(0, |p| p + 1),
                    i + 1
                )));
            }
            match c {
                Column::Time => m.time = Some(i),
                Column::Index => m.index = Some(i),
                Column::Accel(a) => acc[a as usize] = Some(i),
                Column::Gyro(a) => gyr[a as usize] = Some(i),
                Column::Mag(a) => mag[a as usize] = Some(i),
                Column::Temp => m.temp = Some(i),
                Column::Label => m.label = Some(i),
                Column::Ignore => {}
            }
        }
        m.accel = triple("a", acc)?;
        m.gyro = triple("g", gyr)?;
        m.mag = triple("m", mag)?;
        if m.accel.is_none() && m.gyro.is_none() {
            return Err(ImportError::usage(
                "no accelerometer (ax,ay,az) or gyroscope (gx,gy,gz) columns; name them with \
                 --columns",
            ));
        }
        if m.time.is_some() && m.index.is_some() {
            return Err(ImportError::usage(
                "both a time column (t) and a sample-index column (n); name the one not to use \
                 `_` in --columns",
            ));
        }
        m.columns = columns;
        Ok(m)
    }

    /// The comma list of canonical names, as recorded in the session.
    pub fn names(&self) -> String {
        self.columns
            .iter()
            .map(|c| c.name())
            .collect::<Vec<_>>()
            .join(",")
    }
}

fn triple(prefix: &str, idx: [Option<usize>; 3]) -> Result<Option<[usize; 3]>, ImportError> {
    match idx {
        [Some(x), Some(y), Some(z)] => Ok(Some([x, y, z])),
        [None, None, None] => Ok(None),
        _ => {
            let missing: Vec<String> = idx
                .iter()
                .zip(AXES)
                .filter(|(i, _)| i.is_none())
                .map(|(_, a)| format!("{prefix}{a}"))
                .collect();
            Err(ImportError::usage(format!(
                "incomplete axis triple: missing {}; a vector needs all three of {prefix}x, \
                 {prefix}y, {prefix}z",
                missing.join(", ")
            )))
        }
    }
}

/// The result of mapping a header row.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HeaderMapping {
    /// One column per header field.
    pub columns: Vec<Column>,
    /// `name->canonical` for every header field, in order (`?->_` for unknown names).
    pub description: String,
    /// Header names that matched nothing and are ignored.
    pub unknown: Vec<String>,
}

/// Maps header names to columns; unknown names are ignored (listed in `unknown`).
pub fn map_header(fields: &[&str]) -> HeaderMapping {
    let mut columns = Vec::with_capacity(fields.len());
    let mut desc = Vec::with_capacity(fields.len());
    let mut unknown = Vec::new();
    for f in fields {
        let c = Column::from_name(f).unwrap_or_else(|| {
            unknown.push((*f).to_owned());
            Column::Ignore
        });
        desc.push(format!("{}->{}", f.trim(), c.name()));
        columns.push(c);
    }
    HeaderMapping {
        columns,
        description: desc.join(","),
        unknown,
    }
}

/// Decides whether `first` is a header row: some field is not a number where the same field
/// of `second` is one, or (with no second row) every field names a known column.
pub fn looks_like_header(first: &[&str], second: Option<&[&str]>) -> bool {
    let is_num = |s: &str| s.trim().parse::<f64>().is_ok();
    match second {
        Some(second) => first
            .iter()
            .zip(second)
            .any(|(a, b)| !is_num(a) && is_num(b)),
        None => first
            .iter()
            .all(|f| Column::from_name(f).is_some_and(|c| c != Column::Ignore)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_aliases() {
        let m = map_header(&[
            "n_samples",
            "gyr_x",
            "gyr_y",
            "gyr_z",
            "acc_x",
            "acc_y",
            "acc_z",
        ]);
        assert_eq!(m.columns[0], Column::Index);
        assert_eq!(m.columns[1], Column::Gyro(0));
        assert_eq!(m.columns[6], Column::Accel(2));
        assert!(m.unknown.is_empty());
        assert!(m.description.starts_with("n_samples->n,gyr_x->gx"));
        assert_eq!(Column::from_name("Acc X [m/s^2]"), Some(Column::Accel(0)));
        assert_eq!(Column::from_name("time_ms"), Some(Column::Time));
        assert_eq!(Column::from_name("part"), Some(Column::Label));
        assert_eq!(Column::from_name("wibble"), None);
        assert_eq!(Column::from_name("x"), None);
        assert_eq!(Column::from_name("gyro_x_dps"), Some(Column::Gyro(0)));
        assert_eq!(Column::from_name("acc_z_mps2"), Some(Column::Accel(2)));
        assert_eq!(Column::from_name("mag_y_uT"), Some(Column::Mag(1)));
        assert_eq!(Column::from_name("temp_degC"), Some(Column::Temp));
        assert_eq!(Column::from_name("accx_raw"), Some(Column::Accel(0)));
        assert_eq!(Column::from_name("label_g"), None);
    }

    #[test]
    fn column_map_checks() {
        let cols = parse_column_list("t,ax,ay,az").unwrap();
        let m = ColumnMap::new(cols).unwrap();
        assert_eq!(m.time, Some(0));
        assert_eq!(m.accel, Some([1, 2, 3]));
        assert_eq!(m.gyro, None);
        assert_eq!(m.names(), "t,ax,ay,az");
        let e = ColumnMap::new(parse_column_list("t,ax,ay").unwrap()).unwrap_err();
        assert!(e.to_string().contains("missing az"), "{e}");
        let e = ColumnMap::new(parse_column_list("ax,ay,az,ax").unwrap()).unwrap_err();
        assert!(e.to_string().contains("twice"), "{e}");
        assert!(
            parse_column_list("t,bogus")
                .unwrap_err()
                .to_string()
                .contains("bogus")
        );
        assert!(ColumnMap::new(parse_column_list("t,_").unwrap()).is_err());
    }

    #[test]
    fn header_detection() {
        assert!(looks_like_header(&["t", "ax"], Some(&["0.1", "2"])));
        assert!(!looks_like_header(&["x_a", "1"], Some(&["x_a", "2"])));
        assert!(looks_like_header(&["part", "samples"], Some(&["x_a", "2"])));
        assert!(looks_like_header(&["t", "ax"], None));
        assert!(!looks_like_header(&["1", "2"], None));
    }
}
