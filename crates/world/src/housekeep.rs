//! Housekeep placement annotations (Kant et al., ECCV 2022; MIT licence; shipped in
//! `data/housekeep/`) and the placement values the seed's appendix I derives from them.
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
    /// v in [0, 1]: S min-max normalised over the objects kept on this receptacle in
    /// this room (0 for a dropped entry).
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

/// The annotations, indexed by room → receptacle → object.
#[derive(Clone, Debug, Default)]
pub struct Housekeep {
    entries: BTreeMap<String, BTreeMap<String, BTreeMap<String, Entry>>>,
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
            normalize_room(&mut out);
            entries.insert(room, out);
        }
        Ok(Housekeep { entries })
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
            .filter(|(_, e)| !e.dropped)
            .map(|(o, e)| (o.as_str(), e.value))
            .collect();
        normalized(kept)
    }
}

/// Min-max normalisation of each receptacle's kept scores over its objects.
fn normalize_room(room: &mut BTreeMap<String, BTreeMap<String, Entry>>) {
    for objs in room.values_mut() {
        let kept: Vec<i32> = objs
            .values()
            .filter(|e| !e.dropped)
            .map(|e| e.score)
            .collect();
        let (Some(&lo), Some(&hi)) = (kept.iter().min(), kept.iter().max()) else {
            continue;
        };
        for e in objs.values_mut().filter(|e| !e.dropped) {
            e.value = if hi > lo {
                (e.score - lo) as f64 / (hi - lo) as f64
            } else {
                1.0
            };
        }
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
        // N = 15 (the seed's example): correct 1 -> 15, 5 -> 11; incorrect 1 (least likely) -> -15.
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
}
