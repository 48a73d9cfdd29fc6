//! `system/controlDict`: the time control of a run, read once into typed settings.

use std::path::Path;

use crate::foam::{self, Dict, FoamError, FoamResult};

use super::time::{TimeFormat, list_times};

/// `startFrom`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StartFrom {
    /// The earliest time directory.
    FirstTime,
    /// `startTime`.
    StartTime(f64),
    /// The latest time directory.
    LatestTime,
}

/// `writeControl` with its `writeInterval`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WriteControl {
    /// Every `n` time steps.
    TimeStep(u64),
    /// Every `interval` seconds of simulated time; the time step is not changed to hit it.
    RunTime(f64),
    /// Every `interval` seconds of simulated time; an adjustable time step is shortened to hit it.
    AdjustableRunTime(f64),
}

/// The settings of `system/controlDict` that time control needs.
#[derive(Clone, Debug)]
pub struct Control {
    /// Where the run starts.
    pub start_from: StartFrom,
    /// `endTime` (s).
    pub end_time: f64,
    /// `deltaT` (s).
    pub delta_t: f64,
    /// When to write.
    pub write_control: WriteControl,
    /// `purgeWrite`: keep only this many written times (0: keep all).
    pub purge_write: usize,
    /// `writeFormat binary`.
    pub binary: bool,
    /// `writePrecision` (default 6).
    pub write_precision: usize,
    /// `writeCompression on`.
    pub compress: bool,
    /// `timeFormat`.
    pub time_format: TimeFormat,
    /// `timePrecision` (default 6).
    pub time_precision: usize,
    /// `adjustTimeStep` (default no).
    pub adjust_time_step: bool,
    /// `maxCo` (default 1).
    pub max_co: f64,
    /// `maxDeltaT` (default: unlimited).
    pub max_delta_t: f64,
    /// `application`, if given.
    pub application: Option<String>,
    /// The dictionary itself, for keywords read by later models.
    pub dict: Dict,
}

fn one_of<'a>(d: &'a Dict, key: &str, accepted: &[&str], default: &'a str) -> FoamResult<&'a str> {
    let w = d.word_or(key, default)?;
    if accepted.contains(&w) {
        Ok(w)
    } else {
        let pos = d.get(key).map(|e| e.pos.clone()).unwrap_or_default();
        Err(FoamError::at(
            &pos,
            format!(
                "keyword '{key}': unknown value '{w}'; accepted: {}",
                accepted.join(" ")
            ),
        ))
    }
}

impl Control {
    /// Whether the step that just reached time `t` (step `index`, of length `dt`, in a run that started
    /// at `start`) writes, as v1912's `Time::operator++` decides; `write_index` is the run-time write
    /// counter it keeps between steps.
    pub fn write_now(
        &self,
        index: u64,
        t: f64,
        start: f64,
        dt: f64,
        write_index: &mut i64,
    ) -> bool {
        match self.write_control {
            WriteControl::TimeStep(n) => index.is_multiple_of(n),
            WriteControl::RunTime(w) | WriteControl::AdjustableRunTime(w) => {
                let wi = (((t - start) + 0.5 * dt) / w) as i64;
                if wi > *write_index {
                    *write_index = wi;
                    true
                } else {
                    false
                }
            }
        }
    }

    /// Reads `case/system/controlDict`.
    pub fn read(case: &Path) -> FoamResult<Control> {
        let f = foam::read_file(&case.join("system").join("controlDict"))?;
        Self::from_dict(f.body)
    }

    /// Interprets a parsed controlDict.
    pub fn from_dict(d: Dict) -> FoamResult<Control> {
        let start_from = match one_of(
            &d,
            "startFrom",
            &["firstTime", "startTime", "latestTime"],
            "startTime",
        )? {
            "firstTime" => StartFrom::FirstTime,
            "latestTime" => StartFrom::LatestTime,
            _ => StartFrom::StartTime(d.scalar_or("startTime", 0.0)?),
        };
        let stop_at = one_of(
            &d,
            "stopAt",
            &["endTime", "writeNow", "noWriteNow", "nextWrite"],
            "endTime",
        )?;
        let _ = stop_at;
        let end_time = d.scalar("endTime")?;
        let delta_t = d.scalar("deltaT")?;
        if !(delta_t > 0.0 && delta_t.is_finite()) {
            let pos = d.get("deltaT").map(|e| e.pos.clone()).unwrap_or_default();
            return Err(FoamError::at(
                &pos,
                format!("keyword 'deltaT' must be a positive number, found {delta_t}"),
            ));
        }
        let wc = one_of(
            &d,
            "writeControl",
            &["timeStep", "runTime", "adjustableRunTime", "adjustable"],
            "timeStep",
        )?;
        let interval = d.scalar("writeInterval")?;
        let bad_interval = || {
            let pos = d
                .get("writeInterval")
                .map(|e| e.pos.clone())
                .unwrap_or_default();
            FoamError::at(
                &pos,
                format!("keyword 'writeInterval' must be positive, found {interval}"),
            )
        };
        if interval.is_nan() || interval <= 0.0 {
            return Err(bad_interval());
        }
        let write_control = match wc {
            "timeStep" => WriteControl::TimeStep(interval.round().max(1.0) as u64),
            "runTime" => WriteControl::RunTime(interval),
            _ => WriteControl::AdjustableRunTime(interval),
        };
        let binary = one_of(&d, "writeFormat", &["ascii", "binary"], "ascii")? == "binary";
        let compress = match d.get("writeCompression") {
            None => false,
            Some(_) => match d.word("writeCompression")? {
                "compressed" => true,
                "uncompressed" => false,
                _ => d.switch("writeCompression")?,
            },
        };
        let time_format = match one_of(
            &d,
            "timeFormat",
            &["general", "fixed", "scientific"],
            "general",
        )? {
            "fixed" => TimeFormat::Fixed,
            "scientific" => TimeFormat::Scientific,
            _ => TimeFormat::General,
        };
        let nonneg = |key: &str, default: i64| -> FoamResult<usize> {
            let v = d.label_or(key, default)?;
            usize::try_from(v).map_err(|_| {
                let pos = d.get(key).map(|e| e.pos.clone()).unwrap_or_default();
                FoamError::at(
                    &pos,
                    format!("keyword '{key}' must be a non-negative integer"),
                )
            })
        };
        Ok(Control {
            start_from,
            end_time,
            delta_t,
            write_control,
            purge_write: nonneg("purgeWrite", 0)?,
            binary,
            write_precision: nonneg("writePrecision", 6)?.max(1),
            compress,
            time_format,
            time_precision: nonneg("timePrecision", 6)?.max(1),
            adjust_time_step: d.switch_or("adjustTimeStep", false)?,
            max_co: d.scalar_or("maxCo", 1.0)?,
            max_delta_t: d.scalar_or("maxDeltaT", f64::MAX)?,
            application: d.word("application").ok().map(str::to_string),
            dict: d,
        })
    }

    /// The start time for `case`, resolving `firstTime`/`latestTime` against its time directories.
    pub fn start_time(&self, case: &Path) -> FoamResult<f64> {
        match self.start_from {
            StartFrom::StartTime(t) => Ok(t),
            StartFrom::FirstTime | StartFrom::LatestTime => {
                let times = list_times(case)?;
                let pick = if self.start_from == StartFrom::FirstTime {
                    times.first()
                } else {
                    times.last()
                };
                pick.map(|(t, _)| *t)
                    .ok_or_else(|| FoamError::file(case, "no time directory found for startFrom"))
            }
        }
    }

    /// Write options for fields of this run.
    pub fn write_options(&self) -> foam::write::WriteOptions {
        foam::write::WriteOptions {
            format: if self.binary {
                foam::write::Format::Binary
            } else {
                foam::write::Format::Ascii
            },
            precision: self.write_precision,
            compress: self.compress,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ctl(text: &str) -> FoamResult<Control> {
        Control::from_dict(foam::parse_str(text, None)?.body)
    }

    #[test]
    fn reads_the_usual_keys() {
        let c = ctl(
            "startFrom latestTime; endTime 1; deltaT 1e-3; writeControl adjustableRunTime; \
             writeInterval 0.1; purgeWrite 2; writeFormat binary; writePrecision 8; \
             writeCompression off; timeFormat general; timePrecision 6;",
        )
        .unwrap();
        assert_eq!(c.start_from, StartFrom::LatestTime);
        assert_eq!(c.write_control, WriteControl::AdjustableRunTime(0.1));
        assert_eq!(c.purge_write, 2);
        assert!(c.binary && !c.compress);
        assert_eq!(c.write_precision, 8);
    }

    #[test]
    fn rejects_unknown_values_with_the_accepted_list() {
        let e = ctl("endTime 1; deltaT 1; writeControl often; writeInterval 1;").unwrap_err();
        assert!(
            e.message
                .contains("accepted: timeStep runTime adjustableRunTime"),
            "{e}"
        );
        assert_eq!(e.line, 1);
        let e = ctl("endTime 1; deltaT -1; writeInterval 1;").unwrap_err();
        assert!(e.message.contains("deltaT"), "{e}");
        let e = ctl("deltaT 1; writeInterval 1;").unwrap_err();
        assert!(e.message.contains("'endTime'"), "{e}");
    }
}
