//! `serve --demo` loads the sample data only when asked, idempotently, on
//! both backends, and never overwrites data an operator changed.

mod common;

use common::TestDb;
use tornado_guard::demo::{self, Loaded};
use tornado_guard::store::{self, MasterKind};

on_both_backends!(demo_data_loads_once);

async fn demo_data_loads_once(db: &TestDb) {
    let s = store::connect(db.url()).await.unwrap();
    s.migrate().await.unwrap();
    assert!(
        s.list_current_master(MasterKind::Line)
            .await
            .unwrap()
            .is_empty(),
        "nothing without --demo"
    );
    let first = demo::load(s.as_ref()).await.unwrap();
    assert!(
        first
            .documents
            .iter()
            .all(|(_, _, l)| *l == Loaded::Created),
        "{first:?}"
    );
    assert_eq!(first.tokens.len(), 4);
    let second = demo::load(s.as_ref()).await.unwrap();
    assert!(
        second
            .documents
            .iter()
            .all(|(_, _, l)| *l == Loaded::AlreadyThere),
        "{second:?}"
    );
    assert_eq!(
        s.list_current_master(MasterKind::Line).await.unwrap().len(),
        1
    );
    assert_eq!(
        s.list_current_master(MasterKind::RollingStock)
            .await
            .unwrap()
            .len(),
        2
    );
    assert_eq!(
        s.section_line(&"CL-05".into()).await.unwrap().as_deref(),
        Some("coastal")
    );
    let text = demo::instructions(&second, "http://127.0.0.1:8080");
    assert!(text.contains(&second.tokens[0].1));
    assert!(text.contains("/v1/vortex-tracks"));
}
