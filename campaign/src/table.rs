//! The results file: every [`Row`] in one Parquet file with one fixed schema, a column per
//! field of [`Row`] in its order (`case` first), then one per plant effect setting
//! ([`effect_settings`], named after it), Snappy-compressed. The list below and the engine's
//! table of settings are the only places the schema is written down in code: the writer, the
//! reader and the schema check all come from them. `docs/campaigns.md` documents each column.

use crate::campaign::{EFFECT_SETTINGS, effect_settings};
use crate::error::CampaignError;
use crate::row::Row;
use arrow_array::{
    Array, ArrayRef, BooleanArray, Float64Array, RecordBatch, StringArray, UInt8Array, UInt32Array,
    UInt64Array,
};
use arrow_schema::{DataType, Field, Schema, SchemaRef};
use parquet::arrow::ArrowWriter;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::basic::Compression;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use std::fs::File;
use std::path::Path;
use std::sync::Arc;

/// The key of the file metadata entry that marks a campaign results file, and its value: the
/// schema's version.
pub const SCHEMA_KEY: &str = "quad_campaign.schema";
pub const SCHEMA_VERSION: &str = "3";

/// What produced a results file, kept in its Parquet key-value metadata: the campaign's
/// name (`quad_campaign.name`), the seed (`quad_campaign.seed`), the number of cases drawn
/// (`quad_campaign.cases`, the rows `0..cases`) and the campaign file's text
/// (`quad_campaign.file`). With them the file's cases can be drawn and run again.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Provenance {
    pub name: String,
    pub seed: u64,
    pub cases: u64,
    pub file: String,
}

impl Provenance {
    /// Cases `0..cases` of `campaign` under `seed`.
    pub fn of(campaign: &crate::Campaign, seed: u64, cases: u64) -> Self {
        Self {
            name: campaign.name.clone(),
            seed,
            cases,
            file: campaign.text.clone(),
        }
    }

    const NAME: &str = "quad_campaign.name";
    const SEED: &str = "quad_campaign.seed";
    const CASES: &str = "quad_campaign.cases";
    const FILE: &str = "quad_campaign.file";

    fn key_values(&self) -> [KeyValue; 4] {
        [
            KeyValue::new(Self::NAME.into(), self.name.clone()),
            KeyValue::new(Self::SEED.into(), self.seed.to_string()),
            KeyValue::new(Self::CASES.into(), self.cases.to_string()),
            KeyValue::new(Self::FILE.into(), self.file.clone()),
        ]
    }

    /// From a file's key-value metadata: `None` without it (a file written without one), an
    /// error naming the key if an entry is there but unreadable.
    fn from_key_values(kv: &[KeyValue]) -> Result<Option<Self>, String> {
        let get = |key: &str| {
            kv.iter()
                .find(|e| e.key == key)
                .and_then(|e| e.value.clone())
        };
        let Some(name) = get(Self::NAME) else {
            return Ok(None);
        };
        let number = |key: &str| -> Result<u64, String> {
            let v = get(key).ok_or_else(|| format!("metadata `{key}` is missing"))?;
            v.parse()
                .map_err(|_| format!("metadata `{key}` should be a whole number, found `{v}`"))
        };
        Ok(Some(Self {
            name,
            seed: number(Self::SEED)?,
            cases: number(Self::CASES)?,
            file: get(Self::FILE).ok_or_else(|| format!("metadata `{}` is missing", Self::FILE))?,
        }))
    }
}

/// Rows per record batch written.
const BATCH_ROWS: usize = 65_536;

/// How one kind of column is stored and read.
trait Kind {
    type Value;
    type Array: Array + 'static;
    const TYPE: DataType;
    const NULLABLE: bool = false;
    fn array<'a>(values: impl Iterator<Item = &'a Self::Value>) -> ArrayRef
    where
        Self::Value: 'a;
    fn get(a: &Self::Array, i: usize) -> Self::Value;
}

/// Non-null whole numbers and floats.
macro_rules! plain_kind {
    ($kind:ident, $value:ty, $array:ty, $type:expr) => {
        struct $kind;
        impl Kind for $kind {
            type Value = $value;
            type Array = $array;
            const TYPE: DataType = $type;
            fn array<'a>(values: impl Iterator<Item = &'a $value>) -> ArrayRef {
                Arc::new(<$array>::from_iter_values(values.copied()))
            }
            fn get(a: &$array, i: usize) -> $value {
                a.value(i)
            }
        }
    };
}

/// Nullable whole numbers and floats.
macro_rules! nullable_kind {
    ($kind:ident, $value:ty, $array:ty, $type:expr) => {
        struct $kind;
        impl Kind for $kind {
            type Value = Option<$value>;
            type Array = $array;
            const TYPE: DataType = $type;
            const NULLABLE: bool = true;
            fn array<'a>(values: impl Iterator<Item = &'a Option<$value>>) -> ArrayRef {
                Arc::new(values.copied().collect::<$array>())
            }
            fn get(a: &$array, i: usize) -> Option<$value> {
                (!a.is_null(i)).then(|| a.value(i))
            }
        }
    };
}

plain_kind!(U64, u64, UInt64Array, DataType::UInt64);
plain_kind!(U32, u32, UInt32Array, DataType::UInt32);
plain_kind!(U8, u8, UInt8Array, DataType::UInt8);
plain_kind!(F64, f64, Float64Array, DataType::Float64);
nullable_kind!(OptU8, u8, UInt8Array, DataType::UInt8);
nullable_kind!(OptF64, f64, Float64Array, DataType::Float64);

struct Str;
impl Kind for Str {
    type Value = String;
    type Array = StringArray;
    const TYPE: DataType = DataType::Utf8;
    fn array<'a>(values: impl Iterator<Item = &'a String>) -> ArrayRef {
        Arc::new(StringArray::from_iter_values(values))
    }
    fn get(a: &StringArray, i: usize) -> String {
        a.value(i).to_string()
    }
}

struct Bool;
impl Kind for Bool {
    type Value = bool;
    type Array = BooleanArray;
    const TYPE: DataType = DataType::Boolean;
    fn array<'a>(values: impl Iterator<Item = &'a bool>) -> ArrayRef {
        Arc::new(BooleanArray::from(values.copied().collect::<Vec<bool>>()))
    }
    fn get(a: &BooleanArray, i: usize) -> bool {
        a.value(i)
    }
}

/// The column of `batch` called `name`, as the array `K` reads.
fn column<'a, K: Kind>(batch: &'a RecordBatch, name: &str) -> Result<&'a K::Array, String> {
    batch
        .column_by_name(name)
        .ok_or_else(|| format!("no column `{name}`"))?
        .as_any()
        .downcast_ref::<K::Array>()
        .ok_or_else(|| format!("column `{name}` is not {}", K::TYPE))
}

/// The schema: one `name: Kind` per [`Row`] field, in its order, then the effect settings'
/// columns (float64, not null).
macro_rules! columns {
    ($($name:ident: $kind:ident),* $(,)?) => {
        /// The fields of the schema, in order.
        fn fields() -> Vec<Field> {
            let mut f = vec![$(Field::new(stringify!($name), $kind::TYPE, $kind::NULLABLE)),*];
            f.extend(effect_settings().map(|o| Field::new(o.name(), F64::TYPE, F64::NULLABLE)));
            f
        }

        fn arrays(rows: &[Row]) -> Vec<ArrayRef> {
            let mut a = vec![$($kind::array(rows.iter().map(|r| &r.$name))),*];
            a.extend((0..EFFECT_SETTINGS).map(|i| F64::array(rows.iter().map(|r| &r.effects[i]))));
            a
        }

        fn read_batch(batch: &RecordBatch, out: &mut Vec<Row>) -> Result<(), String> {
            $(let $name = column::<$kind>(batch, stringify!($name))?;)*
            let effects = effect_settings()
                .map(|o| column::<F64>(batch, o.name()))
                .collect::<Result<Vec<_>, _>>()?;
            for i in 0..batch.num_rows() {
                out.push(Row {
                    $($name: $kind::get($name, i),)*
                    effects: std::array::from_fn(|k| F64::get(effects[k], i)),
                });
            }
            Ok(())
        }
    };
}

columns! {
    case: U64, draw: U64, seed: U64, controller: Str, algorithm: Str,
    rotor: U8, depth: F64, rotor2: OptU8, depth2: OptF64, onset: F64, length: OptF64,
    mass_scale: F64, ix_scale: F64, iy_scale: F64, iz_scale: F64, kf_scale: F64, km_scale: F64,
    delay_ticks: U32, duration: F64,
    stable: Bool, verdict: Str, verdict_time: OptF64, final_error: OptF64,
    peak_x: F64, peak_y: F64, peak_z: F64, peak_psi: F64, peak_tilt: F64,
    recovery_time: OptF64, saturated_time: F64, peak_voltage: F64, ticks: U64,
    noise_level: F64, effects_seed: U64,
}

/// The Arrow schema of a results file.
pub fn schema() -> SchemaRef {
    Arc::new(Schema::new(fields()))
}

fn results_error(path: &Path) -> impl Fn(String) -> CampaignError + '_ {
    move |message| CampaignError::Results {
        path: path.to_path_buf(),
        message,
    }
}

/// Writes `rows` to a Parquet file at `path` (replacing it) in the campaign schema, with
/// what produced them in its metadata where given.
pub fn write_parquet(
    rows: &[Row],
    path: impl AsRef<Path>,
    provenance: Option<&Provenance>,
) -> Result<(), CampaignError> {
    let path = path.as_ref();
    let fail = results_error(path);
    let file = File::create(path).map_err(|e| fail(format!("cannot write: {e}")))?;
    let mut metadata = vec![KeyValue::new(
        SCHEMA_KEY.to_string(),
        SCHEMA_VERSION.to_string(),
    )];
    metadata.extend(provenance.into_iter().flat_map(Provenance::key_values));
    let props = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_key_value_metadata(Some(metadata))
        .build();
    let mut w =
        ArrowWriter::try_new(file, schema(), Some(props)).map_err(|e| fail(e.to_string()))?;
    for chunk in rows.chunks(BATCH_ROWS) {
        let batch =
            RecordBatch::try_new(schema(), arrays(chunk)).map_err(|e| fail(e.to_string()))?;
        w.write(&batch).map_err(|e| fail(e.to_string()))?;
    }
    w.close().map_err(|e| fail(e.to_string()))?;
    Ok(())
}

/// Reads every row of a results file written by [`write_parquet`] (or by anything that wrote
/// the same schema), in file order. Refuses a file whose columns differ, naming the column.
pub fn read_parquet(path: impl AsRef<Path>) -> Result<Vec<Row>, CampaignError> {
    let path = path.as_ref();
    let fail = results_error(path);
    let builder = open(path)?;
    check_schema(builder.schema()).map_err(|problem| CampaignError::Schema {
        path: path.to_path_buf(),
        problem,
    })?;
    let total = builder.metadata().file_metadata().num_rows();
    let mut rows = Vec::with_capacity(usize::try_from(total).unwrap_or(0));
    for batch in builder.build().map_err(|e| fail(e.to_string()))? {
        let batch = batch.map_err(|e| fail(e.to_string()))?;
        read_batch(&batch, &mut rows).map_err(&fail)?;
    }
    Ok(rows)
}

/// What produced a results file ([`Provenance`]), from its metadata; `None` for a file
/// written without it.
pub fn read_provenance(path: impl AsRef<Path>) -> Result<Option<Provenance>, CampaignError> {
    let path = path.as_ref();
    let builder = open(path)?;
    let kv = builder.metadata().file_metadata().key_value_metadata();
    Provenance::from_key_values(kv.map_or(&[], |v| v.as_slice())).map_err(results_error(path))
}

/// A reader of the Parquet file at `path`, its metadata read.
fn open(path: &Path) -> Result<ParquetRecordBatchReaderBuilder<File>, CampaignError> {
    let fail = results_error(path);
    let file = File::open(path).map_err(|e| fail(format!("cannot read: {e}")))?;
    ParquetRecordBatchReaderBuilder::try_new(file)
        .map_err(|e| fail(format!("not a Parquet file: {e}")))
}

/// Whether `found` is the campaign schema; else the first difference.
fn check_schema(found: &Schema) -> Result<(), String> {
    let want = fields();
    for (i, w) in want.iter().enumerate() {
        let Some(f) = found.fields().get(i) else {
            return Err(format!(
                "column {i} should be `{}`, and is missing",
                w.name()
            ));
        };
        if f.name() != w.name() {
            return Err(format!(
                "column {i} should be `{}`, found `{}`",
                w.name(),
                f.name()
            ));
        }
        if f.data_type() != w.data_type() || f.is_nullable() != w.is_nullable() {
            let null = |n: bool| if n { "nullable" } else { "not null" };
            return Err(format!(
                "column `{}` should be {} ({}), found {} ({})",
                w.name(),
                w.data_type(),
                null(w.is_nullable()),
                f.data_type(),
                null(f.is_nullable())
            ));
        }
    }
    if found.fields().len() > want.len() {
        let extra = found.fields()[want.len()].name();
        let last = want.last().map_or("", |f| f.name().as_str());
        return Err(format!("unexpected column `{extra}` after `{last}`"));
    }
    Ok(())
}
