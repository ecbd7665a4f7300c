//! The one error type every handler returns, rendered as
//! `{"error": {"code", "message", "field"?}}` with a status that fits.

use crate::service::store::StoreError;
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

    pub fn conflict(message: impl Into<String>) -> Self {
        ApiError::new(StatusCode::CONFLICT, "conflict", message)
    }

    /// A body that is not JSON (400) or JSON that does not fit the schema (422).
    pub fn from_json(e: &serde_json::Error) -> Self {
        use serde_json::error::Category;
        let text = e.to_string();
        match e.classify() {
            Category::Data => {
                // serde names the offending field between backticks.
                let field = text.split('`').nth(1).map(str::to_string);
                let code = if text.starts_with("unknown field") {
                    "unknown_field"
                } else {
                    "invalid_field"
                };
                let mut err = ApiError::new(StatusCode::UNPROCESSABLE_ENTITY, code, text);
                err.field = field;
                err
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
        eprintln!("filament: {e}");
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

    #[test]
    fn json_errors_are_classified_and_name_the_field() {
        let e = serde_json::from_str::<crate::sim::SpecInput>(
            r#"{"drive": {"kind": "heave", "amplitude": 1}, "sp": 1, "color": 2}"#,
        )
        .unwrap_err();
        let a = ApiError::from_json(&e);
        assert_eq!(
            (a.status, a.code, a.field.as_deref()),
            (
                StatusCode::UNPROCESSABLE_ENTITY,
                "unknown_field",
                Some("color")
            )
        );
        let e = serde_json::from_str::<crate::sim::SpecInput>("{nope").unwrap_err();
        assert_eq!(ApiError::from_json(&e).status, StatusCode::BAD_REQUEST);
        let e = serde_json::from_str::<crate::sim::SpecInput>(r#"{"sp": 1}"#).unwrap_err();
        assert_eq!(ApiError::from_json(&e).field.as_deref(), Some("drive"));
    }
}
