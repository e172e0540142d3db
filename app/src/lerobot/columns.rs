//! Parquet in and out through arrow, in the types LeRobot's readers expect: vectors as
//! `fixed_size_list<item: float>[N]` (what the `datasets` library makes of
//! `Sequence(Value("float32"), length=N)`), scalars as plain columns, snappy compression.

use std::collections::HashMap;
use std::fs::File;
use std::path::Path;
use std::sync::Arc;

use arrow_array::builder::{Float64Builder, Int64Builder, ListBuilder, StringBuilder};
use arrow_array::cast::AsArray;
use arrow_array::types::{Float32Type, Float64Type, Int32Type, Int64Type};
use arrow_array::{
    Array, ArrayRef, BooleanArray, FixedSizeListArray, Float32Array, Float64Array, Int64Array, RecordBatch,
    StringArray,
};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::basic::Compression;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;

use super::{LeRobotError, LeRobotResult};

/// Columns of one parquet file being built.
#[derive(Debug, Default)]
pub struct Columns {
    fields: Vec<Field>,
    arrays: Vec<ArrayRef>,
}

impl Columns {
    fn push(&mut self, name: &str, array: ArrayRef) {
        self.fields.push(Field::new(
            name,
            array.data_type().clone(),
            array.null_count() > 0,
        ));
        self.arrays.push(array);
    }

    /// Fixed-size float32 vectors, `width` values per row, row after row.
    pub fn f32_vectors(&mut self, name: &str, width: usize, values: Vec<f32>) {
        let item = Arc::new(Field::new("item", DataType::Float32, true));
        let list = FixedSizeListArray::new(item, width as i32, Arc::new(Float32Array::from(values)), None);
        self.push(name, Arc::new(list));
    }

    /// float32 scalars.
    pub fn f32(&mut self, name: &str, values: Vec<f32>) {
        self.push(name, Arc::new(Float32Array::from(values)));
    }

    /// float64 scalars.
    pub fn f64(&mut self, name: &str, values: Vec<Option<f64>>) {
        self.push(name, Arc::new(Float64Array::from(values)));
    }

    /// int64 scalars.
    pub fn i64(&mut self, name: &str, values: Vec<Option<i64>>) {
        self.push(name, Arc::new(Int64Array::from(values)));
    }

    /// Booleans.
    pub fn bool(&mut self, name: &str, values: Vec<bool>) {
        self.push(name, Arc::new(BooleanArray::from(values)));
    }

    /// Strings (null where absent).
    pub fn string(&mut self, name: &str, values: Vec<Option<String>>) {
        self.push(name, Arc::new(StringArray::from(values)));
    }

    /// Lists of strings (LeRobot's `tasks` of an episode).
    pub fn string_lists(&mut self, name: &str, values: &[Vec<String>]) {
        let mut b = ListBuilder::new(StringBuilder::new());
        for row in values {
            for s in row {
                b.values().append_value(s);
            }
            b.append(true);
        }
        self.push(name, Arc::new(b.finish()));
    }

    /// Lists of float64 (LeRobot's per-episode `stats/<feature>/<stat>`).
    pub fn f64_lists(&mut self, name: &str, values: &[Vec<f64>]) {
        let mut b = ListBuilder::new(Float64Builder::new());
        for row in values {
            b.values().append_slice(row);
            b.append(true);
        }
        self.push(name, Arc::new(b.finish()));
    }

    /// Lists of int64 (LeRobot's per-episode `stats/<feature>/count`).
    pub fn i64_lists(&mut self, name: &str, values: &[Vec<i64>]) {
        let mut b = ListBuilder::new(Int64Builder::new());
        for row in values {
            b.values().append_slice(row);
            b.append(true);
        }
        self.push(name, Arc::new(b.finish()));
    }

    /// Write the columns as one row group to `path` (snappy), with `metadata` in the schema.
    pub fn write(self, path: &Path, metadata: HashMap<String, String>) -> LeRobotResult<()> {
        let schema = Arc::new(Schema::new_with_metadata(self.fields, metadata));
        let batch = RecordBatch::try_new(schema.clone(), self.arrays)
            .map_err(|e| LeRobotError::invalid(path, e.to_string()))?;
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| LeRobotError::io(dir, e))?;
        }
        let file = File::create(path).map_err(|e| LeRobotError::io(path, e))?;
        // The metadata also as the file's key-value pairs: where pandas and pyarrow look for it.
        let kv: Vec<KeyValue> = schema
            .metadata()
            .iter()
            .map(|(k, v)| KeyValue::new(k.clone(), v.clone()))
            .collect();
        let props = WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_key_value_metadata((!kv.is_empty()).then_some(kv))
            .build();
        let parquet = |e: parquet::errors::ParquetError| LeRobotError::Parquet {
            path: path.display().to_string(),
            reason: e.to_string(),
        };
        let mut w = ArrowWriter::try_new(file, schema, Some(props)).map_err(parquet)?;
        w.write(&batch).map_err(parquet)?;
        w.close().map_err(parquet)?;
        Ok(())
    }
}

/// A parquet file read whole.
#[derive(Debug)]
pub struct Table {
    path: std::path::PathBuf,
    batch: RecordBatch,
    key_values: HashMap<String, String>,
}

impl Table {
    /// Read `path` into one batch.
    pub fn read(path: &Path) -> LeRobotResult<Self> {
        let file = File::open(path).map_err(|e| LeRobotError::io(path, e))?;
        let parquet = |e: parquet::errors::ParquetError| LeRobotError::Parquet {
            path: path.display().to_string(),
            reason: e.to_string(),
        };
        let builder = ParquetRecordBatchReaderBuilder::try_new(file).map_err(parquet)?;
        let rows = usize::try_from(builder.metadata().file_metadata().num_rows()).unwrap_or(0);
        let schema = builder.schema().clone();
        let key_values = builder
            .metadata()
            .file_metadata()
            .key_value_metadata()
            .map(|kv| {
                kv.iter()
                    .filter_map(|e| e.value.clone().map(|v| (e.key.clone(), v)))
                    .collect()
            })
            .unwrap_or_default();
        let reader = builder.with_batch_size(rows.max(1)).build().map_err(parquet)?;
        let mut batches = Vec::new();
        for b in reader {
            batches.push(b.map_err(|e| LeRobotError::invalid(path, e.to_string()))?);
        }
        let batch = match batches.len() {
            0 => RecordBatch::new_empty(schema),
            1 => batches.remove(0),
            n => {
                return Err(LeRobotError::invalid(
                    path,
                    format!("read in {n} batches, expected one"),
                ));
            }
        };
        Ok(Self {
            path: path.to_path_buf(),
            batch,
            key_values,
        })
    }

    /// Rows.
    pub fn rows(&self) -> usize {
        self.batch.num_rows()
    }

    /// Whether the column exists.
    pub fn has(&self, name: &str) -> bool {
        self.batch.column_by_name(name).is_some()
    }

    /// Column names.
    pub fn column_names(&self) -> Vec<String> {
        self.batch
            .schema()
            .fields()
            .iter()
            .map(|f| f.name().clone())
            .collect()
    }

    fn column(&self, name: &str) -> LeRobotResult<&ArrayRef> {
        self.batch
            .column_by_name(name)
            .ok_or_else(|| LeRobotError::invalid(&self.path, format!("has no column `{name}`")))
    }

    fn no_nulls(&self, name: &str, a: &dyn Array) -> LeRobotResult<()> {
        match (0..a.len()).find(|&i| a.is_null(i)) {
            Some(i) => Err(LeRobotError::invalid(
                &self.path,
                format!("column `{name}` is empty in row {i}"),
            )),
            None => Ok(()),
        }
    }

    /// A numeric column as f64 (float32, float64, int32 or int64).
    pub fn f64(&self, name: &str) -> LeRobotResult<Vec<f64>> {
        let a = self.column(name)?;
        self.no_nulls(name, a.as_ref())?;
        floats(a).ok_or_else(|| {
            LeRobotError::invalid(
                &self.path,
                format!("column `{name}` is {}, not a number", a.data_type()),
            )
        })
    }

    /// An integer column.
    pub fn i64(&self, name: &str) -> LeRobotResult<Vec<i64>> {
        let a = self.column(name)?;
        self.no_nulls(name, a.as_ref())?;
        match a.data_type() {
            DataType::Int64 => Ok(a.as_primitive::<Int64Type>().values().to_vec()),
            DataType::Int32 => Ok(a
                .as_primitive::<Int32Type>()
                .values()
                .iter()
                .map(|v| i64::from(*v))
                .collect()),
            other => Err(LeRobotError::invalid(
                &self.path,
                format!("column `{name}` is {other}, not an integer"),
            )),
        }
    }

    /// A nullable integer column.
    pub fn opt_i64(&self, name: &str) -> LeRobotResult<Vec<Option<i64>>> {
        let a = self.column(name)?;
        match a.data_type() {
            DataType::Int64 => Ok(a.as_primitive::<Int64Type>().iter().collect()),
            other => Err(LeRobotError::invalid(
                &self.path,
                format!("column `{name}` is {other}, not int64"),
            )),
        }
    }

    /// A boolean column.
    pub fn bool(&self, name: &str) -> LeRobotResult<Vec<bool>> {
        let a = self.column(name)?;
        self.no_nulls(name, a.as_ref())?;
        match a.data_type() {
            DataType::Boolean => Ok(a.as_boolean().iter().map(|v| v.unwrap_or(false)).collect()),
            other => Err(LeRobotError::invalid(
                &self.path,
                format!("column `{name}` is {other}, not bool"),
            )),
        }
    }

    /// A string column (None where null).
    pub fn strings(&self, name: &str) -> LeRobotResult<Vec<Option<String>>> {
        let a = self.column(name)?;
        match a.data_type() {
            DataType::Utf8 => Ok(a
                .as_string::<i32>()
                .iter()
                .map(|s| s.map(str::to_owned))
                .collect()),
            DataType::LargeUtf8 => Ok(a
                .as_string::<i64>()
                .iter()
                .map(|s| s.map(str::to_owned))
                .collect()),
            other => Err(LeRobotError::invalid(
                &self.path,
                format!("column `{name}` is {other}, not a string"),
            )),
        }
    }

    /// A vector column of `width` numbers per row (a fixed-size or variable list of floats),
    /// flattened row after row; a row of another length is an error naming it.
    pub fn vectors(&self, name: &str, width: usize) -> LeRobotResult<Vec<f64>> {
        let a = self.column(name)?;
        self.no_nulls(name, a.as_ref())?;
        let rows: Vec<ArrayRef> = match a.data_type() {
            DataType::FixedSizeList(_, _) => {
                let l = a.as_fixed_size_list();
                (0..l.len()).map(|i| l.value(i)).collect()
            }
            DataType::List(_) => {
                let l = a.as_list::<i32>();
                (0..l.len()).map(|i| l.value(i)).collect()
            }
            DataType::LargeList(_) => {
                let l = a.as_list::<i64>();
                (0..l.len()).map(|i| l.value(i)).collect()
            }
            other => {
                return Err(LeRobotError::invalid(
                    &self.path,
                    format!("column `{name}` is {other}, not a list of {width} numbers"),
                ));
            }
        };
        let mut out = Vec::with_capacity(rows.len() * width);
        for (i, r) in rows.iter().enumerate() {
            let v = floats(r).ok_or_else(|| {
                LeRobotError::invalid(
                    &self.path,
                    format!("column `{name}` holds {}, not numbers", r.data_type()),
                )
            })?;
            if v.len() != width {
                return Err(LeRobotError::invalid(
                    &self.path,
                    format!("column `{name}` row {i} has {} values, expected {width}", v.len()),
                ));
            }
            out.extend(v);
        }
        Ok(out)
    }

    /// The file's key-value metadata (e.g. pandas' `pandas` entry).
    pub fn metadata(&self) -> &HashMap<String, String> {
        &self.key_values
    }
}

fn floats(a: &ArrayRef) -> Option<Vec<f64>> {
    Some(match a.data_type() {
        DataType::Float32 => a
            .as_primitive::<Float32Type>()
            .values()
            .iter()
            .map(|v| f64::from(*v))
            .collect(),
        DataType::Float64 => a.as_primitive::<Float64Type>().values().to_vec(),
        DataType::Int64 => a
            .as_primitive::<Int64Type>()
            .values()
            .iter()
            .map(|v| *v as f64)
            .collect(),
        DataType::Int32 => a
            .as_primitive::<Int32Type>()
            .values()
            .iter()
            .map(|v| f64::from(*v))
            .collect(),
        _ => return None,
    })
}
