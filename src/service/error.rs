//! The one error type every handler returns, rendered as
//! `{"error": {"code", "message", "field"?}}` with a status that fits.

use crate::service::store::StoreError;
use crate::sim::model::JsonError;
use crate::sim::SpecError;
use axum::http::{header, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;

#[derive(Debug, Clone, PartialEq)]
pub struct ApiError {
    pub status: StatusCode,
    pub code: &'static str,
    pub message: String,
    pub field: Option<String>,
    /// Seconds, for 429.
    pub retry_after: Option<u64>,
}

impl ApiError {
    pub fn new(status: StatusCode, code: &'static str, message: impl Into<String>) -> Self {
        ApiError {
            status,
            code,
            message: message.into(),
            field: None,
            retry_after: None,
        }
    }

    pub fn with_field(mut self, field: impl Into<String>) -> Self {
        self.field = Some(field.into());
        self
    }

    pub fn not_found(what: &str, id: &str) -> Self {
        ApiError::new(
            StatusCode::NOT_FOUND,
            "not_found",
            format!("no {what} with id {id}"),
        )
    }

    pub fn bad_parameter(name: &str, message: impl Into<String>) -> Self {
        ApiError::new(StatusCode::BAD_REQUEST, "invalid_parameter", message).with_field(name)
    }

    /// An `Idempotency-Key` sent again with another body: the key names
    /// the first submission, so this one cannot be answered with it.
    pub fn idempotency_mismatch(key: &str) -> Self {
        ApiError::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            "idempotency_mismatch",
            format!(
                "Idempotency-Key {key} was used with another body; send the same body to get \
                 the same resource, or a new key for a new submission"
            ),
        )
        .with_field("Idempotency-Key")
    }

    pub fn conflict(message: impl Into<String>) -> Self {
        ApiError::new(StatusCode::CONFLICT, "conflict", message)
    }

    /// A body that is not JSON (400) or JSON that does not fit the schema
    /// (422, naming the field's dotted path).
    pub fn from_json(e: &JsonError) -> Self {
        use serde_json::error::Category;
        let text = e.error.to_string();
        match e.error.classify() {
            Category::Data => {
                let code = if text.starts_with("unknown field") {
                    "unknown_field"
                } else {
                    "invalid_field"
                };
                let err = ApiError::new(StatusCode::UNPROCESSABLE_ENTITY, code, text);
                if e.path.is_empty() {
                    err
                } else {
                    err.with_field(e.path.clone())
                }
            }
            _ => ApiError::new(
                StatusCode::BAD_REQUEST,
                "malformed_json",
                format!("the body is not valid JSON: {text}"),
            ),
        }
    }
}

impl From<SpecError> for ApiError {
    fn from(e: SpecError) -> Self {
        ApiError::new(StatusCode::UNPROCESSABLE_ENTITY, "invalid_field", e.message)
            .with_field(e.field)
    }
}

impl From<StoreError> for ApiError {
    fn from(e: StoreError) -> Self {
        // The cause goes to the log; the client learns only that it failed.
        tracing::error!(error = %e, "store failed");
        ApiError::new(
            StatusCode::SERVICE_UNAVAILABLE,
            "unavailable",
            "the job store is unavailable",
        )
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let mut body = serde_json::json!({"code": self.code, "message": self.message});
        if let Some(f) = &self.field {
            body["field"] = serde_json::Value::String(f.clone());
        }
        let mut resp = (self.status, Json(serde_json::json!({ "error": body }))).into_response();
        if let Some(s) = self.retry_after {
            if let Ok(v) = HeaderValue::from_str(&s.to_string()) {
                resp.headers_mut().insert(header::RETRY_AFTER, v);
            }
        }
        resp
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::model::parse_json;

    fn parse(text: &str) -> ApiError {
        let e = parse_json::<crate::sim::SpecInput>(text.as_bytes()).unwrap_err();
        ApiError::from_json(&e)
    }

    #[test]
    fn json_errors_are_classified_and_name_the_field() {
        let ok = r#""drive": {"kind": "heave", "amplitude": 1}"#;
        let a = parse(&format!(r#"{{{ok}, "sp": 1, "color": 2}}"#));
        assert_eq!(
            (a.status, a.code, a.field.as_deref()),
            (
                StatusCode::UNPROCESSABLE_ENTITY,
                "unknown_field",
                Some("color")
            )
        );
        assert_eq!(parse("{nope").status, StatusCode::BAD_REQUEST);
        assert_eq!(parse(r#"{"sp": 1}"#).field.as_deref(), Some("drive"));
        assert_eq!(
            parse(&format!(r#"{{{ok}, "sp": "x"}}"#)).field.as_deref(),
            Some("sp")
        );
        assert_eq!(
            parse(r#"{"drive": {"kind": "wiggle"}, "sp": 1}"#)
                .field
                .as_deref(),
            Some("drive.kind")
        );
        assert_eq!(
            parse(r#"{"drive": {"kind": "heave", "amplitude": 1, "color": 1}, "sp": 1}"#)
                .field
                .as_deref(),
            Some("drive.color")
        );
        assert_eq!(
            parse(&format!(
                r#"{{{ok}, "sp": 1, "outputs": {{"waveform": {{"snapshots": "many"}}}}}}"#
            ))
            .field
            .as_deref(),
            Some("outputs.waveform.snapshots")
        );
    }
}
