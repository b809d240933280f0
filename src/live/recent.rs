//! A bounded cache of the values used last: at most `capacity` entries, the
//! least recently used dropped first. The refit's caches are small (tens of
//! entries), so a scan of a deque beats hashing.

use std::collections::VecDeque;

/// The `capacity` values used last, by key; most recently used last.
#[derive(Clone, Debug)]
pub struct Recent<K, V> {
    entries: VecDeque<(K, V)>,
    capacity: usize,
}

impl<K: PartialEq, V> Recent<K, V> {
    /// Empty, keeping at most `capacity` (at least 1) entries.
    pub fn new(capacity: usize) -> Self {
        Self {
            entries: VecDeque::new(),
            capacity: capacity.max(1),
        }
    }

    /// The value of `key`, without marking it used.
    pub fn peek(&self, key: &K) -> Option<&V> {
        self.entries.iter().find(|(k, _)| k == key).map(|(_, v)| v)
    }

    /// The value of `key`, made the most recently used; `make` makes it when
    /// absent (the least recently used entry drops when the cache is full).
    pub fn get_or_insert_with(&mut self, key: K, make: impl FnOnce() -> V) -> &mut V {
        let entry = match self.entries.iter().position(|(k, _)| *k == key) {
            Some(i) => self.entries.remove(i),
            None => None,
        };
        let entry = entry.unwrap_or_else(|| {
            if self.entries.len() >= self.capacity {
                self.entries.pop_front();
            }
            (key, make())
        });
        self.entries.push_back(entry);
        let last = self.entries.len() - 1;
        &mut self.entries[last].1
    }

    /// A value whose key satisfies `wanted`, the most recently used first,
    /// without marking it used.
    pub fn find(&self, wanted: impl Fn(&K) -> bool) -> Option<&V> {
        self.entries
            .iter()
            .rev()
            .find(|(k, _)| wanted(k))
            .map(|(_, v)| v)
    }

    /// Entries held.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::Recent;

    #[test]
    fn the_least_recently_used_entry_drops_first() {
        let mut recent = Recent::new(2);
        *recent.get_or_insert_with(1, || "a") = "a";
        recent.get_or_insert_with(2, || "b");
        // 1 used again: 2 is now the oldest.
        assert_eq!(*recent.get_or_insert_with(1, || "not made"), "a");
        recent.get_or_insert_with(3, || "c");
        assert_eq!(recent.len(), 2);
        assert_eq!(recent.peek(&2), None);
        assert_eq!(recent.peek(&1), Some(&"a"));
        assert_eq!(recent.peek(&3), Some(&"c"));
    }
}
