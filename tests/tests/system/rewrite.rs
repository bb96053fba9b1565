//! Rewriting a recording through the mcap writer, for tests that need a file laid out or
//! edited as another writer would leave it.

use std::io::{Seek, Write};

/// Writes `bytes`' metadata records (each after `edit`) and attachments to `w`, in file order.
pub fn copy_metadata_and_attachments<W: Write + Seek>(
    bytes: &[u8],
    w: &mut mcap::Writer<W>,
    mut edit: impl FnMut(&mut mcap::records::Metadata),
) {
    for record in mcap::read::LinearReader::new(bytes).unwrap() {
        match record.unwrap() {
            mcap::records::Record::Metadata(mut m) => {
                edit(&mut m);
                w.write_metadata(&m).unwrap();
            }
            mcap::records::Record::Attachment { header, data, .. } => w
                .attach(&mcap::Attachment {
                    log_time: header.log_time,
                    create_time: header.create_time,
                    name: header.name,
                    media_type: header.media_type,
                    data,
                })
                .unwrap(),
            _ => {}
        }
    }
}
