//! `tornado-guard openapi`: print the OpenAPI document
//! (`tornado-guard openapi > openapi/openapi.json` regenerates the committed copy).

pub fn run() -> anyhow::Result<()> {
    print!("{}", crate::api::openapi_document());
    Ok(())
}
