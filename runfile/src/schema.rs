//! JSON Schemas of the run file's channels, derived from the message types.

use schemars::{JsonSchema, Schema};
use serde_json::Value;

/// The JSON Schema (draft 2020-12, as MCAP's `jsonschema` encoding and Foxglove read it) of a
/// message type, derived from the type that is serialized. Every field of a message type is
/// always written (an absent value as `null`: none skips serializing), so every property is
/// required, the `Option` ones too (schemars leaves those out of `required`).
pub fn message_schema<T: JsonSchema>() -> Schema {
    let mut schema = schemars::SchemaGenerator::default().into_root_schema_for::<T>();
    let root = schema.ensure_object();
    require_all(root);
    if let Some(Value::Object(defs)) = root.get_mut("$defs") {
        for def in defs.values_mut() {
            if let Value::Object(d) = def {
                require_all(d);
            }
        }
    }
    schema
}

/// Adds the object schema `body` (a flattened field's type, derived on its own) to `schema`:
/// its properties (each required, as every field is written), its `$defs`, and no other
/// fields.
pub(crate) fn flatten_into(schema: &mut Schema, body: &Schema) {
    let obj = schema.ensure_object();
    let take = |k: &str| body.get(k).and_then(Value::as_object).cloned();
    if let (Some(Value::Object(props)), Some(more)) =
        (obj.get_mut("properties"), take("properties"))
    {
        props.extend(more);
    }
    if let Some(defs) = take("$defs") {
        match obj.get_mut("$defs") {
            Some(Value::Object(d)) => d.extend(defs),
            _ => {
                obj.insert("$defs".into(), Value::Object(defs));
            }
        }
    }
    obj.insert("additionalProperties".into(), Value::Bool(false));
    require_all(obj);
}

/// Makes every property of an object schema required (those already required first).
pub(crate) fn require_all(obj: &mut serde_json::Map<String, Value>) {
    let Some(Value::Object(props)) = obj.get("properties") else {
        return;
    };
    let mut required: Vec<Value> = match obj.get("required") {
        Some(Value::Array(r)) => r.clone(),
        _ => Vec::new(),
    };
    for k in props.keys() {
        if !required.iter().any(|r| r == k) {
            required.push(Value::from(k.as_str()));
        }
    }
    obj.insert("required".into(), Value::Array(required));
}

/// Adds the fields `names` (a number or `null`, described by `description`) to a schema as
/// named, required properties, and closes it to other fields: for messages whose field names
/// are the channel's (an ensemble's axis, a step record's observables), held in a flattened
/// map of the type.
pub(crate) fn name_properties<'a>(
    schema: &mut Schema,
    names: impl Iterator<Item = &'a str>,
    description: &str,
) {
    let obj = schema.ensure_object();
    let names: Vec<&str> = names.collect();
    if let Some(Value::Object(props)) = obj.get_mut("properties") {
        for n in &names {
            props.insert(
                (*n).to_string(),
                serde_json::json!({
                    "description": description,
                    "type": ["number", "null"],
                    "format": "double",
                }),
            );
        }
    }
    let mut required: Vec<Value> = names.iter().map(|n| Value::from(*n)).collect();
    if let Some(Value::Array(r)) = obj.get("required") {
        required.extend(r.iter().cloned());
    }
    obj.insert("required".into(), Value::Array(required));
    obj.insert("additionalProperties".into(), Value::Bool(false));
}
