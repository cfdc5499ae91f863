//! The `run` workflow through the C ABI: a project file in, the output
//! directory written as `tunnelscan run` writes it ([`crate::pipeline::run`]),
//! the summary and headline as JSON, progress through a callback.

use super::rings::text_out;
use super::{boundary, free_box, path_arg, to_boxed_ptr, try_ref, Castable, Failure, Out};
use crate::pipeline::{self, Observer, RunOptions};
use std::ffi::{c_char, c_void, CString};
use std::path::Path;

/// What a run reports to its progress callback (crosses as `uint32_t`).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum tunnelscan_run_event {
    /// A step begins: `step` of `steps`, `message` says what it does.
    TUNNELSCAN_RUN_STEP = 0,
    /// A warning that does not stop the run, in `message`.
    TUNNELSCAN_RUN_WARNING = 1,
    /// A pass over a scan file (named in `message`) begins.
    TUNNELSCAN_RUN_PASS_BEGIN = 2,
    /// The pass has read `points` points.
    TUNNELSCAN_RUN_PASS_PROGRESS = 3,
    /// The pass has ended.
    TUNNELSCAN_RUN_PASS_END = 4,
}

/// The progress callback of `tunnelscan_run_project`: `user` as given,
/// the event, the step and step count (`TUNNELSCAN_RUN_STEP`), the points
/// read (`TUNNELSCAN_RUN_PASS_PROGRESS`) and a NUL-terminated UTF-8
/// message (never NULL; empty when the event has none), valid during the
/// call only. Calls come one at a time, not necessarily on the calling
/// thread; the callback must not call back into the run.
pub type tunnelscan_run_progress =
    Option<unsafe extern "C" fn(user: *mut c_void, event: tunnelscan_run_event, step: u32, steps: u32, points: u64, message: *const c_char)>;

/// Options of `tunnelscan_run_project` beyond what the project file says.
/// Take `tunnelscan_run_options_default()` and change what you need.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct tunnelscan_run_options {
    /// Also write `registered.las` (a second pass over the scan).
    pub registered: bool,
}

impl From<tunnelscan_run_options> for RunOptions {
    fn from(o: tunnelscan_run_options) -> Self {
        RunOptions { registered: o.registered }
    }
}

/// The default run options (those of `tunnelscan run` without flags).
#[no_mangle]
pub extern "C" fn tunnelscan_run_options_default() -> tunnelscan_run_options {
    let d = RunOptions::default();
    tunnelscan_run_options { registered: d.registered }
}

/// The outcome of a run: its summary (`summary.json`) and headline. Create
/// with `tunnelscan_run_project`, read with `tunnelscan_run_summary_json`
/// and `tunnelscan_run_headline_json`, release with `tunnelscan_run_free`.
pub struct tunnelscan_run {
    _private: [u8; 0],
}

/// What C keeps of a run: the two records as JSON text.
pub(crate) struct RunRecord {
    summary: String,
    headline: String,
}

impl Castable for tunnelscan_run {
    type Rust = RunRecord;
}

/// The C callback as an [`Observer`].
struct Callback {
    f: unsafe extern "C" fn(*mut c_void, tunnelscan_run_event, u32, u32, u64, *const c_char),
    user: *mut c_void,
}

// SAFETY: the run calls the observer one call at a time (never concurrently),
// which is what the callback's documentation promises the C side.
unsafe impl Sync for Callback {}

impl Callback {
    fn call(&self, event: tunnelscan_run_event, step: usize, steps: usize, points: u64, message: &str) {
        let text = CString::new(message.replace('\0', " ")).unwrap_or_default();
        let as_u32 = |n: usize| u32::try_from(n).unwrap_or(u32::MAX);
        // SAFETY: the caller of tunnelscan_run_project gave a valid callback and user pointer.
        unsafe { (self.f)(self.user, event, as_u32(step), as_u32(steps), points, text.as_ptr()) }
    }
}

impl Observer for Callback {
    fn step(&self, step: usize, steps: usize, what: &str) {
        self.call(tunnelscan_run_event::TUNNELSCAN_RUN_STEP, step, steps, 0, what);
    }
    fn warn(&self, message: &str) {
        self.call(tunnelscan_run_event::TUNNELSCAN_RUN_WARNING, 0, 0, 0, message);
    }
    fn pass_begin(&self, scan: &Path) {
        self.call(tunnelscan_run_event::TUNNELSCAN_RUN_PASS_BEGIN, 0, 0, 0, &scan.display().to_string());
    }
    fn pass_progress(&self, points: u64) {
        self.call(tunnelscan_run_event::TUNNELSCAN_RUN_PASS_PROGRESS, 0, 0, points, "");
    }
    fn pass_end(&self) {
        self.call(tunnelscan_run_event::TUNNELSCAN_RUN_PASS_END, 0, 0, 0, "");
    }
}

/// The status of a failed run: that of the library error that caused it
/// (the first one in the chain of what the run was doing), else
/// `TUNNELSCAN_STATUS_INVALID_PARAMETER` (a project file's value); the
/// message is the whole chain, outermost first.
fn failure(e: &anyhow::Error) -> Failure {
    let status = pipeline::cause(e).map_or(super::tunnelscan_status::TUNNELSCAN_STATUS_INVALID_PARAMETER, super::status_of);
    Failure(status, format!("{e:#}"))
}

/// Runs the workflow of the project file `project` (what `tunnelscan run
/// PROJECT --out OUT` does): every input is checked first, every output is
/// staged beside `out` and moved into it only when all succeeded, so a
/// failed run leaves `out` as it was. `options` NULL means
/// `tunnelscan_run_options_default()`; `progress` may be NULL. On success
/// `*out_run` receives the outcome (release with `tunnelscan_run_free`).
///
/// Fails with the status of the input or step that failed
/// (`TUNNELSCAN_STATUS_IO_ERROR`, `_PARSE_ERROR`, ... naming the file and
/// key; `tunnelscan_last_error` has the message).
///
/// # Safety
/// `project` and `out` NUL-terminated UTF-8; `options` NULL or valid;
/// `progress` NULL or a function callable with `user`; `out_run` valid.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_run_project(
    project: *const c_char,
    out: *const c_char,
    options: *const tunnelscan_run_options,
    progress: tunnelscan_run_progress,
    user: *mut c_void,
    out_run: *mut *mut tunnelscan_run,
) -> super::tunnelscan_status {
    boundary(|| {
        let project = path_arg(project, "project")?;
        let out = path_arg(out, "out")?;
        let out_run = Out::required(out_run, "out_run")?;
        let options = options.as_ref().map_or_else(RunOptions::default, |o| RunOptions::from(*o));
        let done = match progress {
            Some(f) => pipeline::run(&project, &out, &options, &Callback { f, user }),
            None => pipeline::run(&project, &out, &options, &pipeline::Silent),
        }
        .map_err(|e| failure(&e))?;
        let record = RunRecord { summary: done.summary_json(), headline: done.headline_json() };
        out_run.write(to_boxed_ptr::<tunnelscan_run>(record));
        Ok(())
    })
}

/// The run's summary (the text of `summary.json`, byte for byte), as UTF-8 with a NUL into
/// `buf` of `len` bytes; its length without the NUL to `out_len` (may be
/// NULL). Too small a buffer (or NULL) gets nothing:
/// `TUNNELSCAN_STATUS_BUFFER_TOO_SMALL`, the length still written.
///
/// # Safety
/// `run` a live handle; `buf` NULL or valid for `len` bytes; `out_len` NULL or valid.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_run_summary_json(run: *const tunnelscan_run, buf: *mut c_char, len: usize, out_len: *mut usize) -> super::tunnelscan_status {
    boundary(|| text_out(&try_ref(run, "run")?.summary, buf, len, out_len, "buf"))
}

/// The run's headline (the line `tunnelscan run` prints on stdout: where
/// the files are and the headline figures, metres), as
/// `tunnelscan_run_summary_json` writes the summary.
///
/// # Safety
/// As `tunnelscan_run_summary_json`.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_run_headline_json(run: *const tunnelscan_run, buf: *mut c_char, len: usize, out_len: *mut usize) -> super::tunnelscan_status {
    boundary(|| text_out(&try_ref(run, "run")?.headline, buf, len, out_len, "buf"))
}

/// Releases a run's outcome. NULL is ignored.
///
/// # Safety
/// `run` is NULL or a live handle, not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn tunnelscan_run_free(run: *mut tunnelscan_run) {
    free_box(run);
}
