//! Reads a ROS1 bag with the `rosbag` crate on one thread: every chunk decompressed, every
//! message record walked. Prints `messages bytes`.
use rosbag::{ChunkRecord, MessageRecord, RosBag};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args().nth(1).ok_or("usage: rosbag-peer BAG")?;
    let bag = RosBag::new(&path)?;
    let (mut messages, mut bytes) = (0u64, 0u64);
    for record in bag.chunk_records() {
        if let ChunkRecord::Chunk(chunk) = record? {
            for m in chunk.messages() {
                if let MessageRecord::MessageData(d) = m? {
                    messages += 1;
                    bytes += d.data.len() as u64;
                }
            }
        }
    }
    println!("{messages} {bytes}");
    Ok(())
}
