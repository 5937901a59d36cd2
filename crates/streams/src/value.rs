//! Opaque values (poses, configurations, trajectories) and the object table that names
//! them for the planner.

use rustc_hash::FxHashMap;
use std::any::Any;
use std::fmt;
use std::hash::{Hash, Hasher};
use std::sync::Arc;

/// What a stream value must support: equality and hashing (so that a stream returning
/// the same value twice yields the same object) and a debug form for diagnostics.
pub trait ValueLike: Any + Send + Sync + fmt::Debug {
    /// Equality with another value of any type.
    fn eq_dyn(&self, other: &dyn ValueLike) -> bool;
    /// A hash consistent with `eq_dyn`.
    fn hash_dyn(&self) -> u64;
    /// Downcasting support.
    fn as_any(&self) -> &dyn Any;
}

impl<T: Any + Send + Sync + fmt::Debug + PartialEq + Hash> ValueLike for T {
    fn eq_dyn(&self, other: &dyn ValueLike) -> bool {
        other
            .as_any()
            .downcast_ref::<T>()
            .is_some_and(|o| o == self)
    }

    fn hash_dyn(&self) -> u64 {
        let mut h = rustc_hash::FxHasher::default();
        std::any::TypeId::of::<T>().hash(&mut h);
        self.hash(&mut h);
        h.finish()
    }

    fn as_any(&self) -> &dyn Any {
        self
    }
}

/// A value held by an object: cheap to clone, compared by content.
#[derive(Clone)]
pub struct Value(Arc<dyn ValueLike>);

impl Value {
    /// Wraps a value.
    pub fn new<T: ValueLike>(v: T) -> Self {
        Value(Arc::new(v))
    }

    /// The value as a `T`, if it is one.
    pub fn get<T: 'static>(&self) -> Option<&T> {
        self.0.as_any().downcast_ref::<T>()
    }
}

impl PartialEq for Value {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0) || self.0.eq_dyn(other.0.as_ref())
    }
}

impl Eq for Value {}

impl Hash for Value {
    fn hash<H: Hasher>(&self, state: &mut H) {
        state.write_u64(self.0.hash_dyn());
    }
}

impl fmt::Debug for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

/// Index of an object.
pub type ObjectId = u32;

/// One object: a named value.
#[derive(Clone, Debug)]
pub struct Object {
    /// The name the planner sees (`v3`, or a constant's name).
    pub name: String,
    /// The value.
    pub value: Value,
}

/// Every object of a problem: the domain constants and initial values, then stream
/// outputs, each value once.
#[derive(Clone, Debug, Default)]
pub struct ObjectTable {
    objects: Vec<Object>,
    by_value: FxHashMap<Value, ObjectId>,
    by_name: FxHashMap<String, ObjectId>,
}

impl ObjectTable {
    /// The object holding `value`, created if new: a `String` that is a free PDDL
    /// name (a lowercase letter, then letters, digits, `-` or `_`) is named by itself,
    /// so that a stream program's `"q0"` reads `q0`; anything else `v<N>`.
    pub fn intern(&mut self, value: Value) -> ObjectId {
        if let Some(&id) = self.by_value.get(&value) {
            return id;
        }
        let own = value
            .get::<String>()
            .filter(|s| is_symbol(s) && !self.by_name.contains_key(s.as_str()))
            .cloned();
        let name = own.unwrap_or_else(|| {
            let mut k = self.objects.len();
            while self.by_name.contains_key(&format!("v{k}")) {
                k += 1;
            }
            format!("v{k}")
        });
        self.insert(name, value)
    }

    /// Adds a named object (a domain constant or a user's initial value). Returns the
    /// existing object when the value is known already.
    pub fn named(&mut self, name: &str, value: Value) -> ObjectId {
        if let Some(&id) = self.by_value.get(&value) {
            return id;
        }
        self.insert(name.to_lowercase(), value)
    }

    fn insert(&mut self, name: String, value: Value) -> ObjectId {
        let id = self.objects.len() as ObjectId;
        self.by_value.insert(value.clone(), id);
        self.by_name.insert(name.clone(), id);
        self.objects.push(Object { name, value });
        id
    }

    /// The object with id `id`.
    pub fn get(&self, id: ObjectId) -> &Object {
        &self.objects[id as usize]
    }

    /// The object called `name`.
    pub fn by_name(&self, name: &str) -> Option<ObjectId> {
        self.by_name.get(name).copied()
    }

    /// Number of objects.
    pub fn len(&self) -> usize {
        self.objects.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.objects.is_empty()
    }
}

/// Whether `s` can stand as an object's name in a plan.
fn is_symbol(s: &str) -> bool {
    let mut chars = s.chars();
    s.len() <= 64
        && chars.next().is_some_and(|c| c.is_ascii_lowercase())
        && chars.all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-' || c == '_')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_values_are_one_object() {
        let mut t = ObjectTable::default();
        let a = t.intern(Value::new((1i64, 2i64)));
        let b = t.intern(Value::new((1i64, 2i64)));
        let c = t.intern(Value::new("other"));
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_eq!(t.get(a).value.get::<(i64, i64)>(), Some(&(1, 2)));
        assert_eq!(t.get(c).name, "v1");
    }

    #[test]
    fn a_string_that_is_a_free_name_names_its_object() {
        let mut t = ObjectTable::default();
        let ids = [
            t.intern(Value::new("q0".to_string())),
            t.intern(Value::new("v2".to_string())),
            t.intern(Value::new(7i64)),
            t.intern(Value::new("not a name".to_string())),
            t.named("b", Value::new(8i64)),
            t.intern(Value::new("b".to_string())),
        ];
        let names: Vec<&str> = ids.iter().map(|&o| t.get(o).name.as_str()).collect();
        // v<N> skips a name a string took; a taken name falls back to v<N>.
        assert_eq!(names, ["q0", "v2", "v3", "v4", "b", "v5"]);
        assert_eq!(t.by_name("q0"), Some(ids[0]));
    }
}
