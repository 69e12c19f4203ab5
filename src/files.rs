//! Controllers and rigs as files: what `pneu tune --output` writes and
//! `pneu --config` / `--rig-file` (and Python) read.
//!
//! A controller file (JSON, or TOML for `.toml`):
//!
//! ```json
//! { "name": "diarc-tuned", "axes": 2, "kind": "diarc", "config": { ...every field of DiarcConfig... } }
//! ```
//!
//! `kind` is `diarc` (`DiarcConfig`), `pid` (`PidConfig`) or `extended`
//! (`ExtendedConfig`); `config` holds every field of that configuration
//! (SI units; per-axis gains as lists of `axes` numbers; unknown fields are
//! errors naming the field). A rig file is `{ "name": ..., "axes": N,
//! "config": { ...every field of RigConfig... } }`. `pneu config NAME`
//! prints the file of a named controller, `pneu config --rig PRESET` of a
//! rig preset: the way to start one.

use crate::controllers::{ControllerConfig, ControllerKind};
use crate::runner::{ControllerSpec, RigPreset, RigSpec};
use diarc::extended::ExtendedConfig;
use diarc::pid::PidConfig;
use diarc::DiarcConfig;
use pneu_model::RigConfig;
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};
use std::path::Path;

/// The file form of a controller configuration for N axes.
// Built once per run, never in a loop: the size difference costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", content = "config", rename_all = "snake_case")]
pub enum ConfigFile<const N: usize> {
    /// The DIARC law.
    Diarc(DiarcConfig<f64, N>),
    /// The PID baseline.
    Pid(PidConfig<f64, N>),
    /// The extended controller.
    Extended(Box<ExtendedConfig<f64, N>>),
}

impl<const N: usize> From<ControllerConfig<N>> for ConfigFile<N> {
    fn from(c: ControllerConfig<N>) -> Self {
        match c {
            ControllerConfig::Diarc(c) => ConfigFile::Diarc(c),
            ControllerConfig::Pid(c) => ConfigFile::Pid(c),
            ControllerConfig::Extended(c) => ConfigFile::Extended(c),
        }
    }
}

impl<const N: usize> From<ConfigFile<N>> for ControllerConfig<N> {
    fn from(c: ConfigFile<N>) -> Self {
        match c {
            ConfigFile::Diarc(c) => ControllerConfig::Diarc(c),
            ConfigFile::Pid(c) => ControllerConfig::Pid(c),
            ConfigFile::Extended(c) => ControllerConfig::Extended(c),
        }
    }
}

fn parse_text(text: &str, toml: bool) -> Result<Value, String> {
    if toml {
        ::toml::from_str::<Value>(text).map_err(|e| e.to_string())
    } else {
        serde_json::from_str::<Value>(text).map_err(|e| e.to_string())
    }
}

fn read(path: &Path) -> Result<Value, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    parse_text(&text, path.extension().is_some_and(|e| e == "toml"))
        .map_err(|e| format!("{}: {e}", path.display()))
}

fn write(path: &Path, v: &Value) -> Result<(), String> {
    let text = if path.extension().is_some_and(|e| e == "toml") {
        ::toml::to_string_pretty(v).map_err(|e| e.to_string())?
    } else {
        serde_json::to_string_pretty(v).map_err(|e| e.to_string())? + "\n"
    };
    std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

fn header(v: &Value, what: &str) -> Result<(String, usize), String> {
    let obj = v
        .as_object()
        .ok_or_else(|| format!("a {what} file is a table with `name`, `axes` and `config`"))?;
    let name = obj
        .get("name")
        .and_then(Value::as_str)
        .unwrap_or("custom")
        .to_string();
    let axes = match obj.get("axes") {
        None => 2,
        Some(a) => a
            .as_u64()
            .map(|a| a as usize)
            .filter(|a| crate::runner::AXES.contains(a))
            .ok_or_else(|| format!("`axes` must be 2, 3 or 4, got {a}"))?,
    };
    Ok((name, axes))
}

fn strip(v: &Value, keep: &[&str]) -> Value {
    let mut o = serde_json::Map::new();
    if let Some(obj) = v.as_object() {
        for (k, x) in obj {
            if keep.contains(&k.as_str()) {
                o.insert(k.clone(), x.clone());
            }
        }
    }
    Value::Object(o)
}

fn unknown_keys(v: &Value, known: &[&str], what: &str) -> Result<(), String> {
    if let Some(obj) = v.as_object() {
        if let Some(k) = obj.keys().find(|k| !known.contains(&k.as_str())) {
            return Err(format!(
                "unknown field `{k}` in the {what} file (expected: {})",
                known.join(", ")
            ));
        }
    }
    Ok(())
}

/// A controller from its file value.
pub fn controller_from_value(v: &Value) -> Result<ControllerSpec, String> {
    unknown_keys(v, &["name", "axes", "kind", "config"], "controller")?;
    let (name, axes) = header(v, "controller")?;
    let body = strip(v, &["kind", "config"]);
    fn parse<const N: usize>(b: Value) -> Result<ControllerConfig<N>, String> {
        serde_json::from_value::<ConfigFile<N>>(b)
            .map(Into::into)
            .map_err(|e| e.to_string())
    }
    let spec = match axes {
        2 => ControllerSpec::Two(Box::new(parse::<2>(body)?), name),
        3 => ControllerSpec::Three(Box::new(parse::<3>(body)?), name),
        _ => ControllerSpec::Four(Box::new(parse::<4>(body)?), name),
    };
    // Validate now, not at the first run.
    match &spec {
        ControllerSpec::Two(c, _) => c.build().map(|_| ()),
        ControllerSpec::Three(c, _) => c.build().map(|_| ()),
        ControllerSpec::Four(c, _) => c.build().map(|_| ()),
        ControllerSpec::Kind(_) => Ok(()),
    }?;
    Ok(spec)
}

/// Read a controller file.
pub fn load_controller(path: &Path) -> Result<ControllerSpec, String> {
    controller_from_value(&read(path)?).map_err(|e| format!("{}: {e}", path.display()))
}

/// The file value of a controller configuration.
pub fn controller_value<const N: usize>(name: &str, cfg: &ControllerConfig<N>) -> Value {
    let body = serde_json::to_value(ConfigFile::from(cfg.clone())).unwrap_or(Value::Null);
    let mut v = json!({ "name": name, "axes": N });
    if let (Some(o), Some(b)) = (v.as_object_mut(), body.as_object()) {
        for (k, x) in b {
            o.insert(k.clone(), x.clone());
        }
    }
    v
}

/// The file value of what a controller specification runs on N axes at
/// period `ts` (Null if it cannot run N axes).
pub fn spec_value(spec: &ControllerSpec, axes: usize, ts: f64) -> Value {
    fn one<const N: usize>(spec: &ControllerSpec, ts: f64) -> Value {
        spec.config::<N>(ts)
            .map(|c| controller_value(&spec.label(), &c))
            .unwrap_or(Value::Null)
    }
    match axes {
        2 => one::<2>(spec, ts),
        3 => one::<3>(spec, ts),
        4 => one::<4>(spec, ts),
        _ => Value::Null,
    }
}

/// Write a controller file.
pub fn save_controller<const N: usize>(
    path: &Path,
    name: &str,
    cfg: &ControllerConfig<N>,
) -> Result<(), String> {
    write(path, &controller_value(name, cfg))
}

/// The file of a named controller for N axes at 1 ms.
pub fn named_controller_value(kind: ControllerKind, axes: usize) -> Value {
    spec_value(&ControllerSpec::Kind(kind), axes, 1e-3)
}

/// A rig from its file value.
pub fn rig_from_value(v: &Value) -> Result<RigSpec, String> {
    unknown_keys(v, &["name", "axes", "config"], "rig")?;
    let (name, axes) = header(v, "rig")?;
    let body = v
        .get("config")
        .cloned()
        .ok_or("a rig file needs `config` (every field of RigConfig)")?;
    fn parse<const N: usize>(b: Value) -> Result<RigConfig<f64, N>, String> {
        let c: RigConfig<f64, N> = serde_json::from_value(b).map_err(|e| e.to_string())?;
        c.validate().map_err(|e| format!("invalid rig: {e}"))?;
        Ok(c)
    }
    Ok(match axes {
        2 => RigSpec::Two(Box::new(parse::<2>(body)?), name),
        3 => RigSpec::Three(Box::new(parse::<3>(body)?), name),
        _ => RigSpec::Four(Box::new(parse::<4>(body)?), name),
    })
}

/// Read a rig file.
pub fn load_rig(path: &Path) -> Result<RigSpec, String> {
    rig_from_value(&read(path)?).map_err(|e| format!("{}: {e}", path.display()))
}

/// The file value of a rig for N axes at period `ts` (Null if it cannot
/// run N axes).
pub fn rig_value(spec: &RigSpec, axes: usize, ts: f64) -> Value {
    fn one<const N: usize>(spec: &RigSpec, ts: f64) -> Value {
        spec.config::<N>(ts)
            .ok()
            .and_then(|c| serde_json::to_value(c).ok())
            .map(|c| json!({ "name": spec.label(), "axes": N, "config": c }))
            .unwrap_or(Value::Null)
    }
    match axes {
        2 => one::<2>(spec, ts),
        3 => one::<3>(spec, ts),
        4 => one::<4>(spec, ts),
        _ => Value::Null,
    }
}

/// The file of a rig preset for N axes at 1 ms.
pub fn preset_rig_value(p: RigPreset, axes: usize) -> Value {
    rig_value(&RigSpec::Preset(p), axes, 1e-3)
}

/// Write a value as a file (TOML for `.toml`, else JSON).
pub fn save_value(path: &Path, v: &Value) -> Result<(), String> {
    write(path, v)
}
