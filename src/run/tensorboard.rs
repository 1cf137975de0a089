//! TensorBoard event files: `tensorflow.Event` protobuf messages (the few fields pgrad writes,
//! declared for `prost`) in TFRecord framing (each record its length and data, each followed by
//! its masked CRC-32C, from the `crc32c` crate), the format TensorBoard, SB3 and CleanRL write.
//!
//! A writer buffers its records until [`EventWriter::flush`], so a killed run leaves a file that
//! reads up to its last flush; [`read_events`] reads one back, checking every CRC.

use std::fs::File;
use std::io::{BufWriter, Read, Write};
use std::path::{Path, PathBuf};

/// `tensorflow.Event` (tensorflow/core/util/event.proto): the fields pgrad writes.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Event {
    #[prost(double, tag = "1")]
    pub wall_time: f64,
    #[prost(int64, tag = "2")]
    pub step: i64,
    #[prost(oneof = "What", tags = "3, 5")]
    pub what: Option<What>,
}

#[derive(Clone, PartialEq, prost::Oneof)]
pub enum What {
    /// The first event of a file: "brain.Event:2".
    #[prost(string, tag = "3")]
    FileVersion(String),
    #[prost(message, tag = "5")]
    Summary(Summary),
}

/// `tensorflow.Summary` (tensorflow/core/framework/summary.proto).
#[derive(Clone, PartialEq, prost::Message)]
pub struct Summary {
    #[prost(message, repeated, tag = "1")]
    pub value: Vec<Value>,
}

/// `tensorflow.Summary.Value`: a scalar, or a tensor with its plugin (the text plugin's string).
#[derive(Clone, PartialEq, prost::Message)]
pub struct Value {
    #[prost(string, tag = "1")]
    pub tag: String,
    #[prost(message, optional, tag = "9")]
    pub metadata: Option<SummaryMetadata>,
    #[prost(oneof = "Kind", tags = "2, 8")]
    pub kind: Option<Kind>,
}

#[derive(Clone, PartialEq, prost::Oneof)]
pub enum Kind {
    #[prost(float, tag = "2")]
    SimpleValue(f32),
    #[prost(message, tag = "8")]
    Tensor(TensorProto),
}

/// `tensorflow.SummaryMetadata`: which plugin shows the value.
#[derive(Clone, PartialEq, prost::Message)]
pub struct SummaryMetadata {
    #[prost(message, optional, tag = "1")]
    pub plugin_data: Option<PluginData>,
}

#[derive(Clone, PartialEq, prost::Message)]
pub struct PluginData {
    #[prost(string, tag = "1")]
    pub plugin_name: String,
    #[prost(bytes = "vec", tag = "2")]
    pub content: Vec<u8>,
}

/// `tensorflow.TensorProto`, as a scalar string (dtype DT_STRING, an empty shape).
#[derive(Clone, PartialEq, prost::Message)]
pub struct TensorProto {
    #[prost(int32, tag = "1")]
    pub dtype: i32,
    #[prost(message, optional, tag = "2")]
    pub tensor_shape: Option<TensorShape>,
    #[prost(bytes = "vec", repeated, tag = "8")]
    pub string_val: Vec<Vec<u8>>,
}

/// `tensorflow.TensorShapeProto` with no dimensions: a scalar.
#[derive(Clone, PartialEq, prost::Message)]
pub struct TensorShape {}

/// tensorflow's `DT_STRING`.
const DT_STRING: i32 = 7;

/// TFRecord's mask of a CRC-32C (a CRC of data that holds CRCs is weak, so it is rotated and
/// offset).
fn masked_crc(bytes: &[u8]) -> u32 {
    let crc = crc32c::crc32c(bytes);
    crc.rotate_right(15).wrapping_add(0xa282_ead8)
}

/// An event file being written.
pub struct EventWriter {
    file: BufWriter<File>,
    path: PathBuf,
}

impl EventWriter {
    /// A new file `events.out.tfevents.<seconds>.<host>` in `dir` (made if missing; `.<n>` is
    /// added if that name is taken, as by a run resumed within the same second), opened with
    /// its file-version event.
    pub fn create(dir: &Path, wall_time: f64) -> std::io::Result<Self> {
        std::fs::create_dir_all(dir)?;
        let stem = format!("events.out.tfevents.{}.{}", wall_time as u64, host());
        let mut path = dir.join(&stem);
        let mut n = 1;
        while path.exists() {
            path = dir.join(format!("{stem}.{n}"));
            n += 1;
        }
        let file = File::options().write(true).create_new(true).open(&path)?;
        let mut writer = EventWriter {
            file: BufWriter::new(file),
            path,
        };
        writer.write(&Event {
            wall_time,
            step: 0,
            what: Some(What::FileVersion("brain.Event:2".into())),
        })?;
        writer.flush()?;
        Ok(writer)
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// One event of scalars at `step` (TensorBoard's x axis).
    pub fn scalars(&mut self, step: u64, wall_time: f64, values: &[(&str, f64)]) -> std::io::Result<()> {
        let value = values
            .iter()
            .map(|&(tag, v)| Value {
                tag: tag.to_string(),
                metadata: None,
                kind: Some(Kind::SimpleValue(v as f32)),
            })
            .collect();
        self.summary(step, wall_time, value)
    }

    /// One text summary (TensorBoard's text plugin renders it as markdown).
    pub fn text(&mut self, step: u64, wall_time: f64, tag: &str, text: &str) -> std::io::Result<()> {
        let value = Value {
            tag: tag.to_string(),
            metadata: Some(SummaryMetadata {
                plugin_data: Some(PluginData {
                    plugin_name: "text".into(),
                    content: Vec::new(),
                }),
            }),
            kind: Some(Kind::Tensor(TensorProto {
                dtype: DT_STRING,
                tensor_shape: Some(TensorShape {}),
                string_val: vec![text.as_bytes().to_vec()],
            })),
        };
        self.summary(step, wall_time, vec![value])
    }

    fn summary(&mut self, step: u64, wall_time: f64, value: Vec<Value>) -> std::io::Result<()> {
        self.write(&Event {
            wall_time,
            step: step as i64,
            what: Some(What::Summary(Summary { value })),
        })
    }

    /// One record, buffered: see [`EventWriter::flush`].
    fn write(&mut self, event: &Event) -> std::io::Result<()> {
        let data = prost::Message::encode_to_vec(event);
        let len = (data.len() as u64).to_le_bytes();
        self.file.write_all(&len)?;
        self.file.write_all(&masked_crc(&len).to_le_bytes())?;
        self.file.write_all(&data)?;
        self.file.write_all(&masked_crc(&data).to_le_bytes())
    }

    /// Hand the buffered records to the file: a killed writer's file reads up to its last flush
    /// (a record the buffer had partly written out is cut, and left out by readers).
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.file.flush()
    }
}

/// This machine's name, for the file name (as TensorBoard's writers name theirs).
fn host() -> String {
    let mut buf = [0u8; 256];
    // SAFETY: the buffer is ours and its length is passed; gethostname writes at most that.
    let ok = unsafe { libc::gethostname(buf.as_mut_ptr().cast(), buf.len()) } == 0;
    let name = buf.iter().position(|&b| b == 0).map_or(&buf[..0], |end| &buf[..end]);
    let name = String::from_utf8_lossy(name).replace(['/', '\\'], "_");
    if ok && !name.is_empty() {
        name
    } else {
        "localhost".into()
    }
}

/// Every whole record of an event file, decoded, each CRC checked; a record cut short at the end
/// (a killed writer's) is left out, and anything else wrong is an error.
pub fn read_events(path: &Path) -> std::io::Result<Vec<Event>> {
    let mut bytes = Vec::new();
    File::open(path)?.read_to_end(&mut bytes)?;
    let bad = |what: &str| std::io::Error::new(std::io::ErrorKind::InvalidData, format!("{}: {what}", path.display()));
    let mut events = Vec::new();
    let mut at = 0;
    while at + 12 <= bytes.len() {
        let len_bytes = &bytes[at..at + 8];
        let crc = u32::from_le_bytes(bytes[at + 8..at + 12].try_into().expect("4 bytes"));
        if masked_crc(len_bytes) != crc {
            return Err(bad("a record's length fails its CRC"));
        }
        let len = u64::from_le_bytes(len_bytes.try_into().expect("8 bytes")) as usize;
        let (start, end) = (at + 12, at + 12 + len);
        if end + 4 > bytes.len() {
            break;
        }
        let crc = u32::from_le_bytes(bytes[end..end + 4].try_into().expect("4 bytes"));
        if masked_crc(&bytes[start..end]) != crc {
            return Err(bad("a record's data fails its CRC"));
        }
        events.push(prost::Message::decode(&bytes[start..end]).map_err(|e| bad(&format!("{e}")))?);
        at = end + 4;
    }
    Ok(events)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::fsio::ScratchDir;

    /// TFRecord's masked CRC-32C on the reference vectors: CRC-32C of "123456789" is 0xe3069283
    /// (RFC 3720's check value), and of 32 zero bytes 0x8a9136aa.
    #[test]
    fn the_crc_is_crc32c_masked() {
        let mask = |crc: u32| crc.rotate_right(15).wrapping_add(0xa282_ead8);
        assert_eq!(crc32c::crc32c(b"123456789"), 0xe306_9283);
        assert_eq!(masked_crc(b"123456789"), mask(0xe306_9283));
        assert_eq!(crc32c::crc32c(&[0u8; 32]), 0x8a91_36aa);
    }

    /// Written and read back: the file-version event first, then the scalars and the text as
    /// given (scalars as f32, TensorBoard's simple_value); a second writer in the same second
    /// takes a new name; a record cut short is left out.
    #[test]
    fn events_read_back_as_written() {
        let tmp = ScratchDir::new().expect("scratch");
        let dir = tmp.path().join("tb");
        let mut w = EventWriter::create(&dir, 1_700_000_000.5).expect("create");
        w.scalars(
            40,
            1_700_000_001.0,
            &[("rollout/ep_rew_mean", 21.5), ("train/loss", -0.125)],
        )
        .expect("write");
        w.text(0, 1_700_000_001.5, "config", "`{\"env\": \"cartpole\"}`")
            .expect("write");
        w.flush().expect("flush");
        let path = w.path().to_path_buf();
        assert!(path
            .file_name()
            .expect("name")
            .to_string_lossy()
            .starts_with("events.out.tfevents.1700000000."));
        let events = read_events(&path).expect("reads");
        assert_eq!(events.len(), 3);
        assert_eq!(events[0].what, Some(What::FileVersion("brain.Event:2".into())));
        let Some(What::Summary(s)) = &events[1].what else {
            panic!("a summary")
        };
        assert_eq!((events[1].step, events[1].wall_time), (40, 1_700_000_001.0));
        assert_eq!(s.value[0].tag, "rollout/ep_rew_mean");
        assert_eq!(s.value[0].kind, Some(Kind::SimpleValue(21.5)));
        assert_eq!(s.value[1].kind, Some(Kind::SimpleValue(-0.125)));
        let Some(What::Summary(t)) = &events[2].what else {
            panic!("a summary")
        };
        let Some(Kind::Tensor(tensor)) = &t.value[0].kind else {
            panic!("a tensor")
        };
        assert_eq!(tensor.string_val, vec![b"`{\"env\": \"cartpole\"}`".to_vec()]);
        assert_eq!(tensor.dtype, DT_STRING);

        let other = EventWriter::create(&dir, 1_700_000_000.9).expect("create");
        assert_ne!(other.path(), path, "a second file of the same second has its own name");

        let bytes = std::fs::read(&path).expect("read");
        std::fs::write(&path, &bytes[..bytes.len() - 3]).expect("cut");
        assert_eq!(
            read_events(&path).expect("reads").len(),
            2,
            "the cut record is left out"
        );
        let mut flipped = bytes.clone();
        flipped[30] ^= 1;
        std::fs::write(&path, &flipped).expect("flip");
        assert!(read_events(&path).is_err(), "a flipped bit fails a CRC");
    }
}
