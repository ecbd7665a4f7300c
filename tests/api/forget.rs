//! Behaviour checked: the API finds and tells. `GET /openapi.yaml` serves
//! the repository's contract byte for byte as YAML, behind the token like
//! every route but `/healthz`.

use crate::helpers::*;

#[test]
fn openapi_yaml_is_served_behind_the_token() {
    let dir = TempDir::new("openapi");
    let server = spawn_server(dir.path(), &["--token", "t0ken"]);
    check_error(&server.get("/openapi.yaml"), 401, "unauthorized", None);
    let r = server.request(
        "GET",
        "/openapi.yaml",
        &[("Authorization", "Bearer t0ken")],
        None,
    );
    check_eq("GET /openapi.yaml status", r.status, 200);
    let ct = r.header("content-type").unwrap_or_default();
    check(
        ct.contains("yaml"),
        "content-type of /openapi.yaml",
        ct,
        "application/yaml",
    );
    let file = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/openapi.yaml"))
        .expect("openapi.yaml is readable");
    check(
        r.text() == file,
        "body of /openapi.yaml",
        r.text().len(),
        "the file's text",
    );
}
