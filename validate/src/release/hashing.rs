//! sha256 and sha512 of every payload byte, both from one read of the bytes: across files in
//! parallel (rayon) for a folder, and for a stream by hashing workers that the reading thread
//! feeds with shared chunks: a file that fits one worker's queue goes whole to the least loaded
//! worker (both digests in one pass, [`Sha2Pair`]) while the next streams to another; a larger
//! file's sha512 goes to the least loaded worker and its sha256 to another, so the two run side
//! by side.

use std::collections::HashMap;
use std::io::{self, Read};
use std::sync::mpsc::{self, Receiver, SyncSender};
use std::sync::Arc;
use std::thread::JoinHandle;

use super::digest::{Sha256, Sha2Pair, Sha512};

/// Bytes read and handed to the hashers at a time.
pub const CHUNK_BYTES: usize = 1 << 20;
/// Chunks queued per worker before the reader waits.
const QUEUE_CHUNKS: usize = 64;
/// Files up to this size are hashed whole by one worker (both digests), so that the queue holds
/// all of one while the next streams to another worker; larger ones are split by digest.
const WHOLE_FILE_BYTES: u64 = (QUEUE_CHUNKS * CHUNK_BYTES) as u64;
/// sha512 costs about this many times sha256 per byte where the CPU has SHA-NI.
const SHA512_WEIGHT: u64 = 2;

/// The two digests of one file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Digests {
    /// SHA-256.
    pub sha256: [u8; 32],
    /// SHA-512.
    pub sha512: [u8; 64],
}

impl Digests {
    /// The digests of `bytes`.
    pub fn of(bytes: &[u8]) -> Self {
        let mut both = Sha2Pair::new();
        both.update(bytes);
        Digests::from(both)
    }

    /// The lowercase hex digest for `algorithm` ("sha256" or "sha512").
    pub fn hex(&self, algorithm: Algorithm) -> String {
        match algorithm {
            Algorithm::Sha256 => hex(&self.sha256),
            Algorithm::Sha512 => hex(&self.sha512),
        }
    }
}

/// The manifest algorithms every BagIt tool supports.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Algorithm {
    /// SHA-256.
    Sha256,
    /// SHA-512.
    Sha512,
}

impl Algorithm {
    /// Both, in manifest order.
    pub const ALL: [Algorithm; 2] = [Algorithm::Sha256, Algorithm::Sha512];

    /// The name in `manifest-<name>.txt`.
    pub fn name(&self) -> &'static str {
        match self {
            Algorithm::Sha256 => "sha256",
            Algorithm::Sha512 => "sha512",
        }
    }

    /// Hex digits of a digest.
    pub fn hex_len(&self) -> usize {
        match self {
            Algorithm::Sha256 => 64,
            Algorithm::Sha512 => 128,
        }
    }

    /// From a manifest name.
    pub fn from_name(name: &str) -> Option<Self> {
        Algorithm::ALL.into_iter().find(|a| a.name() == name)
    }
}

/// Lowercase hex.
pub fn hex(bytes: &[u8]) -> String {
    const DIGITS: &[u8; 16] = b"0123456789abcdef";
    let mut out = String::with_capacity(bytes.len() * 2);
    for &b in bytes {
        out.push(DIGITS[usize::from(b >> 4)] as char);
        out.push(DIGITS[usize::from(b & 15)] as char);
    }
    out
}

/// Reads `reader` to its end once, feeding both hashers; returns the byte count and digests.
pub fn hash_reader(mut reader: impl Read) -> io::Result<(u64, Digests)> {
    let mut both = Sha2Pair::new();
    let mut buffer = vec![0u8; CHUNK_BYTES];
    let mut total = 0u64;
    loop {
        let n = match reader.read(&mut buffer) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        both.update(&buffer[..n]);
        total += n as u64;
    }
    Ok((total, Digests::from(both)))
}

impl From<Sha2Pair> for Digests {
    fn from(both: Sha2Pair) -> Self {
        let (sha256, sha512) = both.finalize();
        Digests { sha256, sha512 }
    }
}

enum Hasher {
    Sha256(Sha256),
    Sha512(Sha512),
    /// Both digests of an entry on one worker (kept under the entry's sha256 key).
    Both(Sha2Pair),
}

/// A chunk buffer (always [`CHUNK_BYTES`] long, so that a recycled one is refilled without
/// being zeroed again) and how many of its bytes are data.
type Chunk = (Arc<Vec<u8>>, usize);

enum Job {
    Start(usize, Algorithm),
    /// Both digests of an entry on this worker.
    StartBoth(usize),
    Data(usize, Algorithm, Chunk),
    /// The next bytes for both digests of a file, on one worker.
    Both(usize, Chunk),
    Done(usize, Algorithm),
    DoneBoth(usize),
}

struct Worker {
    jobs: SyncSender<Job>,
    load: u64,
    handle: JoinHandle<Vec<(usize, Algorithm, Vec<u8>)>>,
}

/// Hashing workers fed from one reading thread.
pub struct StreamHasher {
    workers: Vec<Worker>,
    /// (worker of sha256, worker of sha512) of each started entry.
    assigned: Vec<(usize, usize)>,
    recycled: Receiver<Vec<u8>>,
    recycle: SyncSender<Vec<u8>>,
}

impl StreamHasher {
    /// Starts `threads` workers (at least one).
    pub fn new(threads: usize) -> Self {
        // Every hashed chunk is kept for reuse, so that the reader never zeroes (and faults in)
        // a fresh one once the queues have filled: the pool holds only chunks that were queued
        // before, so memory stays what the queues hold (a new chunk is made only when the pool
        // is empty).
        let (recycle, recycled) = mpsc::sync_channel(QUEUE_CHUNKS * threads.max(1));
        let workers = (0..threads.max(1))
            .map(|_| {
                let (jobs, queue) = mpsc::sync_channel::<Job>(QUEUE_CHUNKS);
                let back = recycle.clone();
                let handle = std::thread::spawn(move || work(queue, back));
                Worker {
                    jobs,
                    load: 0,
                    handle,
                }
            })
            .collect();
        StreamHasher {
            workers,
            assigned: Vec::new(),
            recycled,
            recycle,
        }
    }

    /// A buffer for the next `left` bytes of an entry: a chunk of [`CHUNK_BYTES`] (recycled when
    /// one is free: not zeroed again), or one of `left` bytes for the end of an entry shorter
    /// than a chunk, so that a queue of small files holds their bytes, not a chunk each.
    pub fn buffer(&self, left: u64) -> Vec<u8> {
        if left < CHUNK_BYTES as u64 {
            return vec![0u8; left as usize];
        }
        match self.recycled.try_recv() {
            Ok(buffer) if buffer.len() == CHUNK_BYTES => buffer,
            _ => vec![0u8; CHUNK_BYTES],
        }
    }

    /// Begins an entry of `size` bytes; returns its number.
    pub fn start(&mut self, size: u64) -> usize {
        let id = self.assigned.len();
        // The slower digest to the least loaded worker, the other to the least loaded of the
        // rest: a file's two digests run side by side, never one after the other.
        let pick = |workers: &mut Vec<Worker>, cost: u64, not: Option<usize>| {
            let (index, worker) = workers
                .iter_mut()
                .enumerate()
                .filter(|(i, _)| Some(*i) != not)
                .min_by_key(|(_, w)| w.load)
                .expect("at least two workers, or one and no exclusion");
            worker.load += cost;
            index
        };
        let cost = size.max(1);
        let (a, b) = if size <= WHOLE_FILE_BYTES || self.workers.len() == 1 {
            // Small enough to queue whole: both digests on one worker, files side by side.
            let w = pick(&mut self.workers, cost * (1 + SHA512_WEIGHT), None);
            (w, w)
        } else {
            let b = pick(&mut self.workers, cost * SHA512_WEIGHT, None);
            (pick(&mut self.workers, cost, Some(b)), b)
        };
        self.assigned.push((a, b));
        if a == b {
            self.send(a, Job::StartBoth(id));
        } else {
            self.send(a, Job::Start(id, Algorithm::Sha256));
            self.send(b, Job::Start(id, Algorithm::Sha512));
        }
        id
    }

    /// Hands the first `len` bytes of `chunk` (a [`StreamHasher::buffer`]), the next bytes of
    /// entry `id`, to its workers.
    pub fn feed(&self, id: usize, chunk: Vec<u8>, len: usize) {
        let (a, b) = self.assigned[id];
        let len = len.min(chunk.len());
        let chunk = Arc::new(chunk);
        if a == b {
            return self.send(a, Job::Both(id, (chunk, len)));
        }
        self.send(a, Job::Data(id, Algorithm::Sha256, (chunk.clone(), len)));
        self.send(b, Job::Data(id, Algorithm::Sha512, (chunk, len)));
    }

    /// Ends entry `id`.
    pub fn finish(&self, id: usize) {
        let (a, b) = self.assigned[id];
        if a == b {
            return self.send(a, Job::DoneBoth(id));
        }
        self.send(a, Job::Done(id, Algorithm::Sha256));
        self.send(b, Job::Done(id, Algorithm::Sha512));
    }

    fn send(&self, worker: usize, job: Job) {
        // A worker only stops when its queue closes, so sending cannot fail while it runs.
        let _ = self.workers[worker].jobs.send(job);
    }

    /// Waits for every digest; returns them by entry number.
    pub fn join(self) -> HashMap<usize, Digests> {
        drop(self.recycle);
        let mut sha256 = HashMap::new();
        let mut sha512 = HashMap::new();
        for worker in self.workers {
            drop(worker.jobs);
            for (id, algorithm, digest) in worker.handle.join().unwrap_or_default() {
                match algorithm {
                    Algorithm::Sha256 => sha256.insert(id, digest),
                    Algorithm::Sha512 => sha512.insert(id, digest),
                };
            }
        }
        let mut out = HashMap::new();
        for (id, a) in sha256 {
            let (Some(b), Ok(a)) = (sha512.remove(&id), <[u8; 32]>::try_from(a)) else {
                continue;
            };
            if let Ok(b) = <[u8; 64]>::try_from(b) {
                out.insert(
                    id,
                    Digests {
                        sha256: a,
                        sha512: b,
                    },
                );
            }
        }
        out
    }
}

fn update(
    open: &mut HashMap<(usize, Algorithm), Hasher>,
    id: usize,
    algorithm: Algorithm,
    chunk: &[u8],
) {
    match open.get_mut(&(id, algorithm)) {
        Some(Hasher::Sha256(h)) => h.update(chunk),
        Some(Hasher::Sha512(h)) => h.update(chunk),
        Some(Hasher::Both(h)) => h.update(chunk),
        None => {}
    }
}

/// Hands a chunk-sized buffer back to the reader once no digest needs it (smaller ones are
/// freed).
fn recycle_chunk(recycle: &SyncSender<Vec<u8>>, chunk: Arc<Vec<u8>>) {
    if let Ok(buffer) = Arc::try_unwrap(chunk) {
        if buffer.len() == CHUNK_BYTES {
            let _ = recycle.try_send(buffer);
        }
    }
}

fn work(queue: Receiver<Job>, recycle: SyncSender<Vec<u8>>) -> Vec<(usize, Algorithm, Vec<u8>)> {
    let mut open: HashMap<(usize, Algorithm), Hasher> = HashMap::new();
    let mut done = Vec::new();
    for job in queue {
        match job {
            Job::Start(id, algorithm) => {
                let hasher = match algorithm {
                    Algorithm::Sha256 => Hasher::Sha256(Sha256::new()),
                    Algorithm::Sha512 => Hasher::Sha512(Sha512::new()),
                };
                open.insert((id, algorithm), hasher);
            }
            Job::Data(id, algorithm, (chunk, len)) => {
                update(&mut open, id, algorithm, &chunk[..len]);
                recycle_chunk(&recycle, chunk);
            }
            Job::StartBoth(id) => {
                open.insert((id, Algorithm::Sha256), Hasher::Both(Sha2Pair::new()));
            }
            Job::Both(id, (chunk, len)) => {
                update(&mut open, id, Algorithm::Sha256, &chunk[..len]);
                recycle_chunk(&recycle, chunk);
            }
            Job::Done(id, algorithm) => match open.remove(&(id, algorithm)) {
                Some(Hasher::Sha256(h)) => done.push((id, algorithm, h.finalize().to_vec())),
                Some(Hasher::Sha512(h)) => done.push((id, algorithm, h.finalize().to_vec())),
                _ => {}
            },
            Job::DoneBoth(id) => {
                if let Some(Hasher::Both(h)) = open.remove(&(id, Algorithm::Sha256)) {
                    let (sha256, sha512) = h.finalize();
                    done.push((id, Algorithm::Sha256, sha256.to_vec()));
                    done.push((id, Algorithm::Sha512, sha512.to_vec()));
                }
            }
        }
    }
    done
}
