//! The `[output]` table validated: its channels (each once, at least one),
//! the picture axis and the heatmaps (over swept keys, of a listed channel).

use super::schema::OutputSpec;
use crate::error::{Error, Result};
use crate::study::signals::Channel;

/// The channels `output` names, in order, after checking the whole table
/// against the swept keys `sweep`; errors name `output.KEY`.
pub(super) fn channels(output: &OutputSpec, sweep: &toml::Table) -> Result<Vec<Channel>> {
    let mut channels = Vec::new();
    for (i, c) in output.channels.iter().enumerate() {
        let ch = Channel::parse(c, &format!("output.channels[{i}]"))?;
        if channels.contains(&ch) {
            return Err(Error::invalid(
                format!("output.channels[{i}]"),
                c,
                "is listed twice",
            ));
        }
        channels.push(ch);
    }
    if channels.is_empty() {
        return Err(Error::invalid(
            "output.channels",
            "[]",
            "must name at least one of axle1, axle2, midspan",
        ));
    }
    if let Some(c) = output.profile_highpass {
        if !(c.is_finite() && c > 0.0 && c <= 100.0) {
            return Err(Error::invalid(
                "output.profile-highpass",
                c,
                "must be in (0, 100] cycles/m",
            ));
        }
    }
    if !["time", "position"].contains(&output.x_axis.as_str()) {
        return Err(Error::invalid(
            "output.x-axis",
            &output.x_axis,
            "must be time or position",
        ));
    }
    for h in &output.heatmap {
        for (k, v) in [("x", &h.x), ("y", &h.y)] {
            if !sweep.contains_key(v) {
                let swept: Vec<&String> = sweep.keys().collect();
                return Err(Error::invalid(
                    format!("output.heatmap.{k}"),
                    v,
                    format!("must be a swept key, one of {swept:?}"),
                ));
            }
        }
        if h.x == h.y {
            return Err(Error::invalid(
                "output.heatmap.y",
                &h.y,
                "must differ from output.heatmap.x",
            ));
        }
        if let Some(c) = &h.channel {
            let ch = Channel::parse(c, "output.heatmap.channel")?;
            if !channels.contains(&ch) {
                return Err(Error::invalid(
                    "output.heatmap.channel",
                    c,
                    "must be one of output.channels",
                ));
            }
        }
    }
    Ok(channels)
}
