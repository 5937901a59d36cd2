//! Housekeep placement annotations (Kant et al., ECCV 2022; MIT licence; shipped in
//! `data/housekeep/`) and the placement values the CoCo-TAMP paper's appendix I derives from them.
//!
//! For a room type with N receptacles, each of the 10 annotators labels each
//! (receptacle, object): a correct rank k (1 = most likely) scores N − k + 1; an
//! incorrect rank k (the incorrect list runs from least to most likely) scores
//! −N + k − 1; implausible (0) scores 0. A receptacle that more than half of the
//! annotators call implausible is dropped for that object in that room. The scores
//! are summed over the annotators (S in [−10N, 10N]), organised Room → Surface →
//! Object, and normalised to [0, 1] per (room, receptacle) over the objects kept there,
//! min-max: v = (S − S_min) / (S_max − S_min), so the object people most agree belongs
//! on that receptacle has v = 1 and the least 0 (all get 1 when their scores tie).
//! Distributions are the values of the kept entries renormalised to sum to one: over
//! objects for a receptacle in a room (for placing objects when generating
//! households), and over receptacles for an object in a room (the oracle prior).
//!
//! Min-max values are nearly flat: a receptacle's ~200 kept objects get similar
//! values, and objects people placed elsewhere (summed score ≤ 0) still get most of
//! the mass. [`PlacementValues`] names the other readings a setup can choose
//! ([`Housekeep::with_values`]): `positive` (v ∝ max(S, 0): only objects the
//! annotators placed there on balance), `top-K` (the K best-scored positive objects
//! of each receptacle) and `power-E` (positive values raised to the power E).

use std::collections::BTreeMap;

/// The shipped annotations.
pub const ANNOTATIONS: &str = include_str!("../../../data/housekeep/annotations.tsv");

/// Number of annotators per entry.
pub const ANNOTATORS: usize = 10;

/// A malformed annotation file.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("annotations line {line}: {message}")]
pub struct DataError {
    /// 1-based line number.
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

/// One (room, receptacle, object) entry.
#[derive(Clone, Debug, PartialEq)]
pub struct Entry {
    /// The annotators' labels: k > 0 correct rank, −k incorrect rank, 0 implausible.
    pub labels: [i32; ANNOTATORS],
    /// Summed score S.
    pub score: i32,
    /// How many annotators said implausible.
    pub implausible: usize,
    /// Whether more than half said implausible (the entry is dropped).
    pub dropped: bool,
    /// v in [0, 1]: S normalised over the objects kept on this receptacle in this
    /// room, min-max unless [`Housekeep::with_values`] chose otherwise (0 for a
    /// dropped entry).
    pub value: f64,
}

/// Scores one label for a room with `n` receptacles.
pub fn score(label: i32, n: i32) -> i32 {
    match label {
        0 => 0,
        k if k > 0 => n - k + 1,
        k => -n + (-k) - 1,
    }
}

/// How summed scores become placement values (per room and receptacle, over the
/// objects kept there).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum PlacementValues {
    /// v = (S − S_min) / (S_max − S_min) (the CoCo-TAMP paper's appendix I read literally).
    #[default]
    MinMax,
    /// v = max(S, 0) / S_max: objects with a summed score of 0 or less get nothing.
    Positive,
    /// The positive values of the K best-scored objects; the rest get nothing.
    TopK(usize),
    /// Positive values raised to the power E (sharpened for E > 1).
    Power(u32),
}

impl PlacementValues {
    /// Parses `min-max`, `positive`, `top-K` or `power-E`.
    pub fn parse(s: &str) -> Result<PlacementValues, String> {
        let number = |rest: &str, what: &str| -> Result<usize, String> {
            rest.parse::<usize>()
                .ok()
                .filter(|&n| n > 0 && n <= 10_000)
                .ok_or_else(|| format!("placement values `{s}`: {what} must be 1 to 10000"))
        };
        match s {
            "min-max" => Ok(PlacementValues::MinMax),
            "positive" => Ok(PlacementValues::Positive),
            _ => {
                if let Some(k) = s.strip_prefix("top-") {
                    return Ok(PlacementValues::TopK(number(k, "K")?));
                }
                if let Some(e) = s.strip_prefix("power-") {
                    let e = number(e, "E")?.min(64) as u32;
                    return Ok(PlacementValues::Power(e));
                }
                Err(format!(
                    "unknown placement values `{s}`: expected min-max, positive, top-K or power-E"
                ))
            }
        }
    }

    /// Whether these are the default (min-max) values.
    pub fn is_min_max(&self) -> bool {
        *self == PlacementValues::MinMax
    }
}

impl std::fmt::Display for PlacementValues {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PlacementValues::MinMax => write!(f, "min-max"),
            PlacementValues::Positive => write!(f, "positive"),
            PlacementValues::TopK(k) => write!(f, "top-{k}"),
            PlacementValues::Power(e) => write!(f, "power-{e}"),
        }
    }
}

impl serde::Serialize for PlacementValues {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> serde::Deserialize<'de> for PlacementValues {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        PlacementValues::parse(&s).map_err(serde::de::Error::custom)
    }
}

/// The annotations, indexed by room → receptacle → object.
#[derive(Clone, Debug, Default)]
pub struct Housekeep {
    entries: BTreeMap<String, BTreeMap<String, BTreeMap<String, Entry>>>,
    values: PlacementValues,
}

impl Housekeep {
    /// The shipped annotations.
    pub fn embedded() -> Self {
        Self::parse(ANNOTATIONS).expect("the shipped annotations parse")
    }

    /// Parses a TSV with a header and columns room, receptacle, object, a1..a10.
    pub fn parse(text: &str) -> Result<Self, DataError> {
        let mut raw: BTreeMap<String, BTreeMap<String, BTreeMap<String, [i32; ANNOTATORS]>>> =
            BTreeMap::new();
        for (i, line) in text.lines().enumerate().skip(1) {
            if line.trim().is_empty() {
                continue;
            }
            let err = |message: String| DataError {
                line: i + 1,
                message,
            };
            let cols: Vec<&str> = line.split('\t').collect();
            if cols.len() != 3 + ANNOTATORS {
                return Err(err(format!(
                    "expected {} tab-separated columns, found {}",
                    3 + ANNOTATORS,
                    cols.len()
                )));
            }
            let mut labels = [0; ANNOTATORS];
            for (k, c) in cols[3..].iter().enumerate() {
                labels[k] = c.trim().parse().map_err(|_| {
                    err(format!("annotator {} label `{c}` is not an integer", k + 1))
                })?;
            }
            raw.entry(cols[0].into())
                .or_default()
                .entry(cols[1].into())
                .or_default()
                .insert(cols[2].into(), labels);
        }
        let mut entries = BTreeMap::new();
        for (room, recs) in raw {
            let n = recs.len() as i32;
            let mut out: BTreeMap<String, BTreeMap<String, Entry>> = BTreeMap::new();
            for (rec, objects) in recs {
                let m = objects
                    .into_iter()
                    .map(|(o, labels)| {
                        let s: i32 = labels.iter().map(|&l| score(l, n)).sum();
                        let implausible = labels.iter().filter(|&&l| l == 0).count();
                        (
                            o,
                            Entry {
                                labels,
                                score: s,
                                implausible,
                                dropped: implausible * 2 > ANNOTATORS,
                                value: 0.0,
                            },
                        )
                    })
                    .collect();
                out.insert(rec, m);
            }
            normalize_room(&mut out, PlacementValues::MinMax);
            entries.insert(room, out);
        }
        Ok(Housekeep {
            entries,
            values: PlacementValues::MinMax,
        })
    }

    /// The shipped annotations read with `values`.
    pub fn embedded_with(values: PlacementValues) -> Self {
        Self::embedded().with_values(values)
    }

    /// The same annotations with their values computed as `values` says.
    pub fn with_values(mut self, values: PlacementValues) -> Self {
        for room in self.entries.values_mut() {
            normalize_room(room, values);
        }
        self.values = values;
        self
    }

    /// How the values were computed.
    pub fn values(&self) -> PlacementValues {
        self.values
    }

    /// Room types.
    pub fn rooms(&self) -> impl Iterator<Item = &str> {
        self.entries.keys().map(String::as_str)
    }

    /// Receptacle types of a room type.
    pub fn receptacles(&self, room: &str) -> impl Iterator<Item = &str> {
        self.entries
            .get(room)
            .into_iter()
            .flat_map(|r| r.keys().map(String::as_str))
    }

    /// Every object type.
    pub fn objects(&self) -> Vec<&str> {
        let mut all: Vec<&str> = self
            .entries
            .values()
            .flat_map(|r| r.values().flat_map(|o| o.keys().map(String::as_str)))
            .collect();
        all.sort_unstable();
        all.dedup();
        all
    }

    /// One entry.
    pub fn entry(&self, room: &str, receptacle: &str, object: &str) -> Option<&Entry> {
        self.entries.get(room)?.get(receptacle)?.get(object)
    }

    /// p(receptacle | room, object) over the kept receptacles, most likely first.
    pub fn surface_distribution(&self, room: &str, object: &str) -> Vec<(&str, f64)> {
        let kept: Vec<(&str, f64)> = self
            .entries
            .get(room)
            .into_iter()
            .flat_map(|r| r.iter())
            .filter_map(|(rec, objs)| {
                objs.get(object)
                    .filter(|e| !e.dropped)
                    .map(|e| (rec.as_str(), e.value))
            })
            .collect();
        normalized(kept)
    }

    /// p(object | room, receptacle) over the objects kept there, most likely first.
    pub fn object_distribution(&self, room: &str, receptacle: &str) -> Vec<(&str, f64)> {
        let kept: Vec<(&str, f64)> = self
            .entries
            .get(room)
            .and_then(|r| r.get(receptacle))
            .into_iter()
            .flat_map(|objs| objs.iter())
            .filter(|(_, e)| !e.dropped && e.value > 0.0)
            .map(|(o, e)| (o.as_str(), e.value))
            .collect();
        normalized(kept)
    }
}

/// Each receptacle's kept scores normalised over its objects as `values` says.
fn normalize_room(room: &mut BTreeMap<String, BTreeMap<String, Entry>>, values: PlacementValues) {
    for objs in room.values_mut() {
        let mut kept: Vec<i32> = objs
            .values()
            .filter(|e| !e.dropped)
            .map(|e| e.score)
            .collect();
        kept.sort_unstable_by(|a, b| b.cmp(a));
        let (Some(&hi), Some(&lo)) = (kept.first(), kept.last()) else {
            continue;
        };
        // Top-K keeps scores at or above the K-th best (ties at the cut stay).
        let cut = match values {
            PlacementValues::TopK(k) => kept.get(k - 1).copied().unwrap_or(lo),
            _ => i32::MIN,
        };
        for e in objs.values_mut().filter(|e| !e.dropped) {
            e.value = value(values, e.score, lo, hi, cut);
        }
    }
}

/// The value of summed score `s` on a receptacle whose kept scores run from `lo` to
/// `hi` (`cut`: the top-K threshold).
fn value(values: PlacementValues, s: i32, lo: i32, hi: i32, cut: i32) -> f64 {
    let positive = if hi > 0 {
        f64::from(s.max(0)) / f64::from(hi)
    } else {
        0.0
    };
    match values {
        PlacementValues::MinMax if hi > lo => f64::from(s - lo) / f64::from(hi - lo),
        PlacementValues::MinMax => 1.0,
        PlacementValues::Positive => positive,
        PlacementValues::TopK(_) if s >= cut => positive,
        PlacementValues::TopK(_) => 0.0,
        PlacementValues::Power(e) => positive.powi(e as i32),
    }
}

fn normalized(mut v: Vec<(&str, f64)>) -> Vec<(&str, f64)> {
    let total: f64 = v.iter().map(|x| x.1).sum();
    if total > 0.0 {
        v.iter_mut().for_each(|x| x.1 /= total);
    }
    v.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(b.0)));
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scores_follow_the_seed() {
        // N = 15 (the CoCo-TAMP paper's example): correct 1 -> 15, 5 -> 11; incorrect 1 (least likely) -> -15.
        assert_eq!(score(1, 15), 15);
        assert_eq!(score(5, 15), 11);
        assert_eq!(score(-1, 15), -15);
        assert_eq!(score(-5, 15), -11);
        assert_eq!(score(0, 15), 0);
    }

    #[test]
    fn hand_computed_toaster_rows() {
        let h = Housekeep::embedded();
        // kitchen has 16 receptacles. counter: -10,1,6,-1,1,1,1,3,-7,1 ->
        // -7 + 16 + 11 - 16 + 16 + 16 + 16 + 14 - 10 + 16 = 72.
        let counter = h.entry("kitchen", "counter", "toaster").unwrap();
        assert_eq!(counter.score, 72);
        assert!(!counter.dropped);
        // top_cabinet: 1,0,4,0,4,4,3,1,-1,3 -> 16+0+13+0+13+13+14+16-16+14 = 83.
        let top = h.entry("kitchen", "top_cabinet", "toaster").unwrap();
        assert_eq!(top.score, 83);
        // v is min-max over the objects kept on the kitchen counter.
        let kept: Vec<i32> = h
            .objects()
            .iter()
            .filter_map(|o| h.entry("kitchen", "counter", o))
            .filter(|e| !e.dropped)
            .map(|e| e.score)
            .collect();
        let (lo, hi) = (*kept.iter().min().unwrap(), *kept.iter().max().unwrap());
        assert!((counter.value - (72 - lo) as f64 / (hi - lo) as f64).abs() < 1e-12);
        let best_on_counter = h.object_distribution("kitchen", "counter")[0].0;
        assert_eq!(
            h.entry("kitchen", "counter", best_on_counter)
                .unwrap()
                .score,
            hi
        );
        // carpet: six annotators said implausible, more than half: dropped.
        let carpet = h.entry("kitchen", "carpet", "toaster").unwrap();
        assert_eq!(carpet.implausible, 6);
        assert!(carpet.dropped);
        let dist = h.surface_distribution("kitchen", "toaster");
        assert!(dist.iter().all(|(r, _)| *r != "carpet"));
        assert!((dist.iter().map(|x| x.1).sum::<f64>() - 1.0).abs() < 1e-12);
        let value = |r: &str| h.entry("kitchen", r, "toaster").unwrap().value;
        let total: f64 = dist.iter().map(|(r, _)| value(r)).sum();
        assert!(dist
            .iter()
            .all(|(r, p)| (p - value(r) / total).abs() < 1e-12));
    }

    #[test]
    fn the_shipped_data_has_the_documented_shape() {
        let h = Housekeep::embedded();
        assert_eq!(h.rooms().count(), 17);
        assert_eq!(h.objects().len(), 269);
        assert_eq!(
            h.rooms().map(|r| h.receptacles(r).count()).sum::<usize>(),
            128
        );
    }

    #[test]
    fn malformed_rows_name_their_line() {
        let e = Housekeep::parse("header\nkitchen\tcounter\ttoaster\t1\t2\n").unwrap_err();
        assert_eq!(e.line, 2);
        let e = Housekeep::parse("header\nk\tc\to\t1\t2\t3\t4\t5\t6\t7\t8\t9\tx\n").unwrap_err();
        assert!(e.message.contains("annotator 10"));
    }

    #[test]
    fn placement_values_parse_and_read_the_scores_as_named() {
        for name in ["min-max", "positive", "top-5", "power-3"] {
            assert_eq!(PlacementValues::parse(name).unwrap().to_string(), name);
        }
        for bad in ["top-0", "top-x", "power-", "max", ""] {
            assert!(PlacementValues::parse(bad).is_err(), "{bad}");
        }
        let (lo, hi) = (-4, 8);
        assert_eq!(value(PlacementValues::MinMax, -4, lo, hi, 0), 0.0);
        assert_eq!(value(PlacementValues::Positive, -4, lo, hi, 0), 0.0);
        assert_eq!(value(PlacementValues::Positive, 4, lo, hi, 0), 0.5);
        assert_eq!(value(PlacementValues::Power(2), 4, lo, hi, 0), 0.25);
        assert_eq!(value(PlacementValues::TopK(3), 4, lo, hi, 6), 0.0);
        let top = Housekeep::embedded_with(PlacementValues::TopK(5));
        let (room, rec) = ("kitchen", "counter");
        assert!(top.object_distribution(room, rec).len() <= 10);
        assert!(top.object_distribution(room, rec).len() >= 5);
        assert_eq!(top.values(), PlacementValues::TopK(5));
    }
}
