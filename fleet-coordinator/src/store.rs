//! The mission store: every accepted mission and its task states in an
//! embedded ACID database (redb) under the data directory. A mission is
//! written (and the write committed to disk) before its reply or event
//! goes out, so a gateway killed at any moment loses nothing it said.

use crate::lifecycle::MissionRecord;
use redb::{Database, ReadableDatabase, ReadableTable, TableDefinition};
use std::path::{Path, PathBuf};

/// mission id → `MissionRecord` as JSON.
const MISSIONS: TableDefinition<&str, &[u8]> = TableDefinition::new("missions");

/// What went wrong with the store.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error("cannot create the data directory {path}: {source}")]
    Dir {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("mission store {path}: {reason}")]
    Db { path: PathBuf, reason: String },
}

/// The open store.
pub struct Store {
    db: Database,
    path: PathBuf,
}

impl Store {
    /// Opens (or creates) `missions.redb` in `dir`.
    pub fn open(dir: &Path) -> Result<Store, StoreError> {
        std::fs::create_dir_all(dir).map_err(|source| StoreError::Dir {
            path: dir.to_path_buf(),
            source,
        })?;
        let path = dir.join("missions.redb");
        let db = Database::create(&path).map_err(|e| StoreError::Db {
            path: path.clone(),
            reason: e.to_string(),
        })?;
        let store = Store { db, path };
        // Make sure the table exists, so reads never find it missing.
        store.write(|t| {
            let _ = t;
            Ok(())
        })?;
        Ok(store)
    }

    fn err(&self, e: impl std::fmt::Display) -> StoreError {
        StoreError::Db {
            path: self.path.clone(),
            reason: e.to_string(),
        }
    }

    fn write(
        &self,
        f: impl FnOnce(&mut redb::Table<&str, &[u8]>) -> Result<(), redb::StorageError>,
    ) -> Result<(), StoreError> {
        let txn = self.db.begin_write().map_err(|e| self.err(e))?;
        {
            let mut table = txn.open_table(MISSIONS).map_err(|e| self.err(e))?;
            f(&mut table).map_err(|e| self.err(e))?;
        }
        txn.commit().map_err(|e| self.err(e))
    }

    /// Stores `records` in one transaction (durable when this returns).
    pub fn save(&self, records: &[&MissionRecord]) -> Result<(), StoreError> {
        let mut rows = Vec::with_capacity(records.len());
        for r in records {
            let json = serde_json::to_vec(r).map_err(|e| self.err(e))?;
            rows.push((r.view.id.to_string(), json));
        }
        self.write(|t| {
            for (k, v) in &rows {
                t.insert(k.as_str(), v.as_slice())?;
            }
            Ok(())
        })
    }

    /// Every stored mission. Rows that no longer decode are skipped and
    /// counted (returned second), never fatal.
    pub fn load_all(&self) -> Result<(Vec<MissionRecord>, usize), StoreError> {
        let txn = self.db.begin_read().map_err(|e| self.err(e))?;
        let table = txn.open_table(MISSIONS).map_err(|e| self.err(e))?;
        let mut out = Vec::new();
        let mut bad = 0;
        for row in table.iter().map_err(|e| self.err(e))? {
            let (k, v) = row.map_err(|e| self.err(e))?;
            match serde_json::from_slice::<MissionRecord>(v.value()) {
                Ok(r) => out.push(r),
                Err(e) => {
                    tracing::error!(mission = k.value(), error = %e, "stored mission does not decode; skipped");
                    bad += 1;
                }
            }
        }
        Ok((out, bad))
    }

    /// Where the database file is.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flotilla_protocol::alloc::{Action, Capability, TaskSpec};
    use flotilla_protocol::ids::{MissionId, TaskId};
    use flotilla_protocol::mission::MissionPriority;

    fn record(text: &str) -> MissionRecord {
        let spec = TaskSpec {
            id: TaskId::new_random(),
            mission: None,
            action: Action::Navigate,
            target: Some("kitchen".into()),
            destination: None,
            capability: Capability::Mobility,
            priority: 5,
            deps: vec![],
            same_robot_as_dep: false,
            limits: Default::default(),
        };
        MissionRecord::new(
            MissionId::new_random(),
            text,
            MissionPriority::High,
            Some("req-1".into()),
            None,
            vec![(spec, "go".into(), 3.0)],
            1,
        )
        .0
    }

    #[test]
    fn missions_survive_reopening() {
        let dir = std::env::temp_dir().join(format!("flotilla-store-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let a = record("go to the kitchen");
        let mut b = record("find the book");
        {
            let s = Store::open(&dir).unwrap();
            s.save(&[&a, &b]).unwrap();
            b.seq = 7;
            s.save(&[&b]).unwrap();
        }
        let s = Store::open(&dir).unwrap();
        let (mut all, bad) = s.load_all().unwrap();
        assert_eq!(bad, 0);
        all.sort_by_key(|r| r.view.text.clone());
        assert_eq!(all.len(), 2);
        assert_eq!(all[0], b);
        assert_eq!(all[1], a);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn an_unwritable_data_dir_is_reported() {
        let e = Store::open(Path::new("/proc/flotilla-no/such"))
            .err()
            .unwrap();
        assert!(e.to_string().contains("/proc/flotilla-no/such"), "{e}");
    }
}
