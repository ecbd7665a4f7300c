//! The one error type every handler returns, rendered as
//! `{"error": {"code", "message", "field"?}}` with a status that fits.
//!
//! Invariants: the code is an [`ErrorCode`], never a string built at the
//! call site, and the status is the code's (openapi.yaml's table pairs
//! each code with one status); a code is chosen from the typed cause
//! (which check failed), never from reading an error's message.

use crate::service::store::StoreError;
use crate::service::sweep::SweepError;
use crate::sim::model::{JsonCause, JsonError};
use crate::sim::SpecError;
use axum::http::{header, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde::Serialize;

/// Every `error.code` the API answers, serialised as today's strings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ErrorCode {
    InvalidJson,
    InvalidParameter,
    Unauthorized,
    NotFound,
    MethodNotAllowed,
    Conflict,
    PayloadTooLarge,
    InvalidField,
    UnknownField,
    TooManyPoints,
    TooCostly,
    IdempotencyMismatch,
    QueueFull,
    Unavailable,
}

impl ErrorCode {
    /// Every code, for tests and documentation checks.
    pub const ALL: [ErrorCode; 14] = [
        ErrorCode::InvalidJson,
        ErrorCode::InvalidParameter,
        ErrorCode::Unauthorized,
        ErrorCode::NotFound,
        ErrorCode::MethodNotAllowed,
        ErrorCode::Conflict,
        ErrorCode::PayloadTooLarge,
        ErrorCode::InvalidField,
        ErrorCode::UnknownField,
        ErrorCode::TooManyPoints,
        ErrorCode::TooCostly,
        ErrorCode::IdempotencyMismatch,
        ErrorCode::QueueFull,
        ErrorCode::Unavailable,
    ];

    /// The code as the body spells it.
    pub fn as_str(self) -> &'static str {
        match self {
            ErrorCode::InvalidJson => "invalid_json",
            ErrorCode::InvalidParameter => "invalid_parameter",
            ErrorCode::Unauthorized => "unauthorized",
            ErrorCode::NotFound => "not_found",
            ErrorCode::MethodNotAllowed => "method_not_allowed",
            ErrorCode::Conflict => "conflict",
            ErrorCode::PayloadTooLarge => "payload_too_large",
            ErrorCode::InvalidField => "invalid_field",
            ErrorCode::UnknownField => "unknown_field",
            ErrorCode::TooManyPoints => "too_many_points",
            ErrorCode::TooCostly => "too_costly",
            ErrorCode::IdempotencyMismatch => "idempotency_mismatch",
            ErrorCode::QueueFull => "queue_full",
            ErrorCode::Unavailable => "unavailable",
        }
    }

    /// The HTTP status that goes with the code.
    pub fn status(self) -> StatusCode {
        match self {
            ErrorCode::InvalidJson | ErrorCode::InvalidParameter => StatusCode::BAD_REQUEST,
            ErrorCode::Unauthorized => StatusCode::UNAUTHORIZED,
            ErrorCode::NotFound => StatusCode::NOT_FOUND,
            ErrorCode::MethodNotAllowed => StatusCode::METHOD_NOT_ALLOWED,
            ErrorCode::Conflict => StatusCode::CONFLICT,
            ErrorCode::PayloadTooLarge => StatusCode::PAYLOAD_TOO_LARGE,
            ErrorCode::InvalidField
            | ErrorCode::UnknownField
            | ErrorCode::TooManyPoints
            | ErrorCode::TooCostly
            | ErrorCode::IdempotencyMismatch => StatusCode::UNPROCESSABLE_ENTITY,
            ErrorCode::QueueFull => StatusCode::TOO_MANY_REQUESTS,
            ErrorCode::Unavailable => StatusCode::SERVICE_UNAVAILABLE,
        }
    }
}

impl std::fmt::Display for ErrorCode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct ApiError {
    pub code: ErrorCode,
    pub message: String,
    pub field: Option<String>,
    /// Seconds, for 429 and 503.
    pub retry_after: Option<u64>,
}

impl ApiError {
    pub fn new(code: ErrorCode, message: impl Into<String>) -> Self {
        ApiError {
            code,
            message: message.into(),
            field: None,
            retry_after: None,
        }
    }

    /// The status the response carries: the code's.
    pub fn status(&self) -> StatusCode {
        self.code.status()
    }

    pub fn with_field(mut self, field: impl Into<String>) -> Self {
        self.field = Some(field.into());
        self
    }

    /// Asks the client to retry after `seconds` (`Retry-After`).
    pub fn with_retry_after(mut self, seconds: u64) -> Self {
        self.retry_after = Some(seconds);
        self
    }

    /// A spec field that broke a rule, under `code` (`invalid_field`,
    /// `too_costly`, `too_many_points`): the field and message of `e`.
    pub fn spec(code: ErrorCode, e: SpecError) -> Self {
        ApiError::new(code, e.message).with_field(e.field)
    }

    pub fn not_found(what: &str, id: &str) -> Self {
        ApiError::new(ErrorCode::NotFound, format!("no {what} with id {id}"))
    }

    pub fn bad_parameter(name: &str, message: impl Into<String>) -> Self {
        ApiError::new(ErrorCode::InvalidParameter, message).with_field(name)
    }

    /// An `Idempotency-Key` sent again with another body: the key names
    /// the first submission, so this one cannot be answered with it.
    pub fn idempotency_mismatch(key: &str) -> Self {
        ApiError::new(
            ErrorCode::IdempotencyMismatch,
            format!(
                "Idempotency-Key {key} was used with another body; send the same body to get \
                 the same resource, or a new key for a new submission"
            ),
        )
        .with_field("Idempotency-Key")
    }

    /// A response body that could not be encoded (a value serde_json
    /// rejects): logged, and answered as a failure rather than as null.
    pub fn encoding(e: &serde_json::Error) -> Self {
        tracing::error!(error = %e, "response encoding failed");
        ApiError::new(ErrorCode::Unavailable, "the response could not be encoded")
    }

    pub fn conflict(message: impl Into<String>) -> Self {
        ApiError::new(ErrorCode::Conflict, message)
    }

    /// A body that is not JSON (400) or JSON that does not fit the schema
    /// (422, naming the field's dotted path).
    pub fn from_json(e: &JsonError) -> Self {
        let text = e.message();
        match e.cause {
            JsonCause::Syntax => ApiError::new(
                ErrorCode::InvalidJson,
                format!("the body is not valid JSON: {text}"),
            ),
            cause => {
                let code = if cause == JsonCause::UnknownField {
                    ErrorCode::UnknownField
                } else {
                    ErrorCode::InvalidField
                };
                let err = ApiError::new(code, text);
                if e.path.is_empty() {
                    err
                } else {
                    err.with_field(e.path.clone())
                }
            }
        }
    }
}

impl From<SpecError> for ApiError {
    fn from(e: SpecError) -> Self {
        ApiError::spec(ErrorCode::InvalidField, e)
    }
}

impl From<SweepError> for ApiError {
    fn from(e: SweepError) -> Self {
        match e {
            SweepError::TooManyPoints { .. } => {
                ApiError::new(ErrorCode::TooManyPoints, e.message()).with_field(e.field())
            }
            SweepError::Spec(s) => ApiError::from(s),
        }
    }
}

impl From<StoreError> for ApiError {
    fn from(e: StoreError) -> Self {
        // The cause goes to the log; the client learns only that it failed.
        tracing::error!(error = %e, "store failed");
        ApiError::new(ErrorCode::Unavailable, "the job store is unavailable")
    }
}

impl ApiError {
    /// `{"code", "message", "field"?}`: what the response's `error` holds
    /// (and a sweep's dry run answers with a 200).
    pub fn body(&self) -> serde_json::Value {
        let mut body = serde_json::json!({"code": self.code, "message": self.message});
        if let Some(f) = &self.field {
            body["field"] = serde_json::Value::String(f.clone());
        }
        body
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let body = self.body();
        let mut resp = (self.status(), Json(serde_json::json!({ "error": body }))).into_response();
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
            (a.status(), a.code, a.field.as_deref()),
            (
                StatusCode::UNPROCESSABLE_ENTITY,
                ErrorCode::UnknownField,
                Some("color")
            )
        );
        assert_eq!(parse("{nope").code, ErrorCode::InvalidJson);
        assert_eq!(parse(r#"{"sp": 1}"#).code, ErrorCode::InvalidField);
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

    #[test]
    fn codes_serialise_as_their_strings() {
        for c in ErrorCode::ALL {
            assert_eq!(
                serde_json::to_value(c).ok(),
                Some(serde_json::Value::String(c.as_str().into()))
            );
        }
    }

    /// openapi.yaml's error table names every code with its status.
    #[test]
    fn openapi_documents_every_code_with_its_status() {
        let doc = include_str!("../../openapi.yaml");
        for c in ErrorCode::ALL {
            let row = format!("| {} | `{}` |", c.status().as_u16(), c.as_str());
            assert!(doc.contains(&row), "openapi.yaml lacks the row {row}");
        }
    }
}
