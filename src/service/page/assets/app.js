// filament's browser page: a client of the JSON API under /v1, nothing
// more. The server sends the same HTML for /, /sweeps/{id} and /jobs/{id};
// this script reads the path and draws that page. Live progress comes from
// the server-sent event streams, read with fetch (EventSource cannot send
// the bearer header). The token, when the server asks for one, is kept in
// sessionStorage: for this tab, gone when it closes.
"use strict";

const TOKEN_KEY = "filament-token";
// Event streams the list page keeps open at once: browsers allow six
// HTTP/1.1 connections per host, and the page still needs some for fetches.
const MAX_STREAMS = 4;
const TERMINAL = ["succeeded", "failed", "cancelled"];

// ---------------------------------------------------------------------------
// The API.

class ApiError extends Error {
  constructor(status, body) {
    const e = (body && body.error) || {};
    super(e.message || `HTTP ${status}`);
    this.status = status;
    this.code = e.code || "";
    this.field = e.field || "";
  }
}

function authHeaders(extra) {
  const h = Object.assign({}, extra || {});
  const token = sessionStorage.getItem(TOKEN_KEY);
  if (token) h.Authorization = `Bearer ${token}`;
  return h;
}

// A request to the API; resolves to the Response when it is 2xx, rejects
// with an ApiError otherwise (and shows the token prompt on a 401).
async function request(path, options) {
  const opts = Object.assign({}, options || {});
  opts.headers = authHeaders(opts.headers);
  const r = await fetch(path, opts);
  if (r.ok) return r;
  let body = null;
  try { body = await r.json(); } catch (_) { body = null; }
  const err = new ApiError(r.status, body);
  if (r.status === 401) showTokenPrompt(sessionStorage.getItem(TOKEN_KEY) ? "That token was refused." : "");
  throw err;
}

async function getJson(path) {
  return (await request(path, { headers: { Accept: "application/json" } })).json();
}

async function postJson(path, value) {
  const r = await request(path, {
    method: "POST",
    headers: { "Content-Type": "application/json", Accept: "application/json" },
    body: value === undefined ? undefined : JSON.stringify(value),
  });
  return r.status === 204 ? null : r.json();
}

// Reads a server-sent event stream, calling onEvent(name, data) for each
// event; resolves when the server closes it, rejects when `signal` aborts.
async function followEvents(path, onEvent, signal) {
  const r = await request(path, { headers: { Accept: "text/event-stream" }, signal });
  const reader = r.body.pipeThrough(new TextDecoderStream()).getReader();
  let buffer = "";
  for (;;) {
    const { value, done } = await reader.read();
    if (done) return;
    buffer = (buffer + value).replace(/\r\n?/g, "\n");
    let end;
    while ((end = buffer.indexOf("\n\n")) >= 0) {
      const block = buffer.slice(0, end);
      buffer = buffer.slice(end + 2);
      let name = "message";
      const data = [];
      for (const line of block.split("\n")) {
        if (line.startsWith("event:")) name = line.slice(6).trim();
        else if (line.startsWith("data:")) data.push(line.slice(5).replace(/^ /, ""));
      }
      if (data.length) onEvent(name, data.join("\n"));
    }
  }
}

// ---------------------------------------------------------------------------
// Small DOM helpers.

// el("td", {class: "num"}, "text", child...): an element; attributes set
// with setAttribute, text as text nodes (never parsed as HTML).
function el(tag, attrs, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (v === false || v === null || v === undefined) continue;
    if (k.startsWith("on")) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v === true ? "" : String(v));
  }
  for (const c of children.flat()) {
    if (c === null || c === undefined || c === false) continue;
    e.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return e;
}

const main = () => document.getElementById("main");

function setPage(title, ...children) {
  document.title = `${title} · filament`;
  const m = main();
  m.replaceChildren(...children);
}

function fmt(x, digits) {
  if (x === null || x === undefined || x === "") return "";
  if (typeof x !== "number") return String(x);
  if (x === 0) return "0";
  const a = Math.abs(x);
  return a >= 1e4 || a < 1e-3 ? x.toExponential((digits || 4) - 1) : x.toPrecision(digits || 4);
}

// "2026-12-17T08:11:05.123Z" as "2026-12-17 08:11:05" (UTC, as the API).
function when(t) {
  return t ? el("time", { datetime: t, title: `${t} (UTC)` }, t.slice(0, 19).replace("T", " ")) : "";
}

function statusBadge(status, id) {
  return el("span", { class: `status status-${status}`, id }, status);
}

function progressCell(done, total, id) {
  const wrap = el("span", { class: "progress", id });
  wrap.append(
    el("progress", { max: total || 1, value: done, "aria-label": "progress" }),
    el("span", { class: "progress-text" }, `${done} / ${total}`)
  );
  return wrap;
}

function setProgress(wrap, done, total) {
  if (!wrap) return;
  const bar = wrap.querySelector("progress");
  bar.max = total || 1;
  bar.value = done;
  wrap.querySelector(".progress-text").textContent = `${done} / ${total}`;
}

function setStatus(span, status) {
  if (!span) return;
  span.textContent = status;
  span.className = `status status-${status}`;
}

// Cancel only while something runs, delete only once everything ended
// (the API answers 409 otherwise).
function syncButtons(status) {
  const ended = TERMINAL.includes(status);
  for (const id of ["cancel-sweep", "cancel-job"]) {
    const b = document.getElementById(id);
    if (b) b.disabled = ended;
  }
  for (const id of ["delete-sweep", "delete-job"]) {
    const b = document.getElementById(id);
    if (b) b.disabled = !ended;
  }
}

function notice(text, bad) {
  return el("p", { class: bad ? "notice bad" : "notice", role: bad ? "alert" : "status" }, text);
}

// The error text for a failed load: a 401 is handled by the prompt.
function failure(err) {
  if (err instanceof ApiError && err.status === 401) return notice("Waiting for a token.", false);
  return notice(`Could not load: ${err.message}`, true);
}

function varied(vary) {
  return Object.keys(vary || {})[0] || "";
}

function describeVary(vary) {
  const k = varied(vary);
  const r = (vary || {})[k];
  if (!k) return "";
  if (Array.isArray(r)) return `${k}: ${r.length} values`;
  return `${k} ${fmt(r.from)} to ${fmt(r.to)}, ${r.steps} ${r.scale === "log" ? "log" : "linear"}`;
}

function describeDrive(d) {
  if (!d) return "";
  if (d.max_angle_deg !== undefined) return `${d.kind}, ${fmt(d.max_angle_deg)}°`;
  return `${d.kind} ${fmt(d.amplitude)}`;
}

// ---------------------------------------------------------------------------
// The token prompt.

function showTokenPrompt(message) {
  const box = document.getElementById("token-prompt");
  document.getElementById("token-error").textContent = message || "";
  if (box.hidden) {
    box.hidden = false;
    document.getElementById("token-input").focus();
  }
}

function setUpTokenPrompt() {
  document.getElementById("token-form").addEventListener("submit", (ev) => {
    ev.preventDefault();
    const value = document.getElementById("token-input").value.trim();
    if (!value) return;
    sessionStorage.setItem(TOKEN_KEY, value);
    document.getElementById("token-prompt").hidden = true;
    route();
  });
}

// ---------------------------------------------------------------------------
// The list page: the form, the sweeps, the jobs.

const FIELDS = [
  // id, label, type, default, hint
  ["drive", "Drive", "select", "heave", ""],
  ["amplitude", "Amplitude h0/L", "number", "0.1", ""],
  ["sp", "Sperm number Sp", "number", "4", ""],
  ["drag_ratio", "Drag ratio ξ⊥/ξ∥", "number", "1.5", ""],
  ["vary", "Vary", "select", "sp", ""],
  ["from", "From", "number", "2", ""],
  ["to", "To", "number", "8", ""],
  ["steps", "Points", "number", "6", ""],
  ["scale", "Scale", "select", "linear", ""],
  ["tolerance", "Tolerance (relative)", "number", "", "default 1e-4"],
];
const ADVANCED = [
  ["beads", "Beads", "number", "", "default from Sp"],
  ["steps_per_cycle", "Steps per cycle", "number", "", "default 200"],
  ["cycles", "Most cycles", "number", "", "default 400"],
  ["start", "Start", "select", "straight", ""],
  ["snapshots", "Waveform snapshots", "number", "", "none"],
  ["error_estimate", "Error estimate", "checkbox", true, ""],
];
const OPTIONS = {
  drive: [["heave", "heave"], ["torque", "torque"], ["torque_angle", "torque by end angle"]],
  vary: [["sp", "Sp"], ["amplitude", "amplitude or angle"], ["drag_ratio", "drag ratio"]],
  scale: [["linear", "linear"], ["log", "log"]],
  start: [["straight", "straight"], ["linear", "linear theory shape"]],
};

function field([id, label, type, value, hint]) {
  const input = type === "select"
    ? el("select", { id, name: id, "aria-describedby": `err-${id}` },
        OPTIONS[id].map(([v, t]) => el("option", { value: v, selected: v === value }, t)))
    : el("input", {
        id, name: id, type: type === "checkbox" ? "checkbox" : "text",
        inputmode: type === "number" ? "decimal" : null, value: type === "checkbox" ? null : value,
        checked: type === "checkbox" && value, placeholder: hint || null, autocomplete: "off",
        "aria-describedby": `err-${id}`,
      });
  const err = el("p", { class: "error", id: `err-${id}`, "aria-live": "polite" });
  if (type === "checkbox") {
    return el("div", { class: "field check" }, el("label", { for: id }, input, label), err);
  }
  return el("div", { class: "field" }, el("label", { for: id, id: `label-${id}` }, label), input, err);
}

function sweepForm() {
  const form = el("form", { id: "sweep-form", novalidate: true },
    el("div", { class: "fields" }, FIELDS.map(field)),
    el("details", {}, el("summary", {}, "Resolution and outputs"),
      el("div", { class: "fields" }, ADVANCED.map(field))),
    el("p", { class: "error", id: "err-form", role: "alert" }),
    el("div", { class: "actions" }, el("button", { type: "submit", id: "submit-sweep" }, "Submit sweep")));
  form.addEventListener("submit", (ev) => { ev.preventDefault(); submitSweep(form); });
  form.addEventListener("change", (ev) => { if (ev.target.id === "drive" || ev.target.id === "vary") syncForm(form); });
  setTimeout(() => syncForm(form), 0);
  return el("section", { class: "card", "aria-labelledby": "form-title" },
    el("h2", { id: "form-title" }, "New sweep"), form);
}

// Labels that follow the drive, and the base field the range replaces.
function syncForm(form) {
  const drive = form.querySelector("#drive").value;
  const label = { heave: "Amplitude h0/L", torque: "Amplitude B L/k", torque_angle: "End angle (degrees)" }[drive];
  form.querySelector("#label-amplitude").textContent = label;
  const vary = form.querySelector("#vary").value;
  for (const id of ["amplitude", "sp", "drag_ratio"]) {
    form.querySelector(`#${id}`).disabled = id === vary;
  }
}

// The dotted field of an API error, as the id of the input it is about.
function inputFor(path) {
  const p = path.replace(/^base\./, "").split(".");
  if (p[0] === "vary") {
    if (p.length >= 3 && ["from", "to", "steps", "scale"].includes(p[2])) return p[2];
    return p.length === 1 ? "vary" : "from";
  }
  if (p[0] === "drive") return p[1] === "amplitude" || p[1] === "max_angle_deg" ? "amplitude" : "drive";
  if (p[0] === "outputs") return "snapshots";
  return document.getElementById(p[0]) ? p[0] : "form";
}

function clearErrors(form) {
  for (const e of form.querySelectorAll(".error")) e.textContent = "";
  for (const e of form.querySelectorAll("[aria-invalid]")) e.removeAttribute("aria-invalid");
}

function showError(form, id, message) {
  const target = form.querySelector(`#err-${id}`) ? id : "form";
  form.querySelector(`#err-${target}`).textContent = message;
  const input = form.querySelector(`#${target}`);
  if (input) {
    input.setAttribute("aria-invalid", "true");
    input.focus();
  }
}

class FormError extends Error {
  constructor(id, message) { super(message); this.id = id; }
}

function number(form, id, required) {
  const text = form.querySelector(`#${id}`).value.trim();
  if (text === "") {
    if (required) throw new FormError(id, "is required");
    return undefined;
  }
  const x = Number(text);
  if (!Number.isFinite(x)) throw new FormError(id, `not a number: ${text}`);
  return x;
}

// The sweep the form describes, as POST /v1/sweeps takes it.
function sweepBody(form) {
  const drive = form.querySelector("#drive").value;
  const vary = form.querySelector("#vary").value;
  const angle = drive === "torque_angle";
  const ampKey = angle ? "max_angle_deg" : "amplitude";
  const range = {
    from: number(form, "from", true), to: number(form, "to", true),
    steps: number(form, "steps", true), scale: form.querySelector("#scale").value,
  };
  const base = { drive: { kind: angle ? "torque" : drive } };
  base.drive[ampKey] = vary === "amplitude" ? range.from : number(form, "amplitude", true);
  base.sp = vary === "sp" ? range.from : number(form, "sp", true);
  const gamma = vary === "drag_ratio" ? undefined : number(form, "drag_ratio", false);
  if (gamma !== undefined) base.drag_ratio = gamma;
  for (const id of ["tolerance", "beads", "steps_per_cycle", "cycles"]) {
    const v = number(form, id, false);
    if (v !== undefined) base[id] = v;
  }
  base.start = form.querySelector("#start").value;
  const snapshots = number(form, "snapshots", false);
  if (snapshots !== undefined) base.outputs = { waveform: { snapshots } };
  if (!form.querySelector("#error_estimate").checked) base.error_estimate = false;
  const key = vary === "amplitude" ? ampKey : vary;
  return { base, vary: { [key]: range } };
}

async function submitSweep(form) {
  clearErrors(form);
  let body;
  try {
    body = sweepBody(form);
  } catch (e) {
    if (e instanceof FormError) return showError(form, e.id, e.message);
    throw e;
  }
  const button = form.querySelector("#submit-sweep");
  button.disabled = true;
  try {
    const sweep = await postJson("/v1/sweeps", body);
    location.assign(`/sweeps/${encodeURIComponent(sweep.id)}`);
  } catch (e) {
    if (!(e instanceof ApiError)) throw e;
    if (e.status !== 401) showError(form, e.field ? inputFor(e.field) : "form", e.field ? `${e.message} (${e.field})` : e.message);
  } finally {
    button.disabled = false;
  }
}

function sweepRow(s) {
  return el("tr", { "data-id": s.id },
    el("td", {}, el("a", { href: `/sweeps/${encodeURIComponent(s.id)}` }, s.id)),
    el("td", {}, statusBadge(s.status)),
    el("td", {}, progressCell(s.progress.done, s.progress.total)),
    el("td", {}, describeVary(s.vary)),
    el("td", {}, describeDrive(s.base && s.base.drive)),
    el("td", { class: "muted" }, when(s.created_at)));
}

function jobRow(j) {
  const f = j.progress ? j.progress.fraction : 0;
  return el("tr", { "data-id": j.id },
    el("td", {}, el("a", { href: `/jobs/${encodeURIComponent(j.id)}` }, j.id)),
    el("td", {}, statusBadge(j.status)),
    el("td", {}, el("progress", { max: 1, value: f, "aria-label": "progress" }),
      el("span", { class: "progress-text" }, `${Math.round(f * 100)} %`)),
    el("td", {}, describeDrive(j.spec && j.spec.drive)),
    el("td", { class: "num" }, j.spec && j.spec.sp !== undefined ? `Sp ${fmt(j.spec.sp)}` : ""),
    el("td", {}, j.sweep_id ? el("a", { href: `/sweeps/${encodeURIComponent(j.sweep_id)}` }, "sweep") : ""),
    el("td", { class: "muted" }, when(j.created_at)));
}

function table(id, heads, rows, empty) {
  if (!rows.length) return el("p", { class: "muted", id }, empty);
  return el("div", { class: "table-wrap" }, el("table", { id },
    el("thead", {}, el("tr", {}, heads.map((h) => el("th", { scope: "col" }, h)))),
    el("tbody", {}, rows)));
}

// New sweeps and jobs (a lab script's, another tab's) appear within this.
const LIST_POLL_MS = 3000;

// The list page's state: which drawing is current (a new one, after the
// token prompt, retires the old one's timer), what it shows, and the event
// streams it follows.
const listState = { generation: 0, signature: "", streams: null };

async function listPage() {
  const generation = ++listState.generation;
  listState.signature = "";
  const box = el("div", { id: "lists" }, el("p", { class: "muted" }, "Loading…"));
  setPage("sweeps and jobs", el("h1", {}, "Sweeps and jobs"), sweepForm(), box);
  await refreshLists(box, generation);
  const timer = setInterval(() => {
    if (generation !== listState.generation) return clearInterval(timer);
    if (document.visibilityState === "visible") refreshLists(box, generation).catch(() => {});
  }, LIST_POLL_MS);
}

async function refreshLists(box, generation) {
  let sweeps, jobs;
  try {
    [sweeps, jobs] = await Promise.all([getJson("/v1/sweeps?page_size=50"), getJson("/v1/jobs?page_size=50")]);
  } catch (e) {
    if (!listState.signature) box.replaceChildren(failure(e));
    return;
  }
  if (generation !== listState.generation) return;
  // Redrawn only when an item came, went or changed status (the event
  // streams move the progress bars): a redraw moves the keyboard focus.
  const signature = JSON.stringify([sweeps.sweeps.map((s) => [s.id, s.status]),
    jobs.jobs.map((j) => [j.id, j.status])]);
  if (signature === listState.signature) return;
  listState.signature = signature;
  const active = document.activeElement;
  const focused = active && box.contains(active) ? active.getAttribute("href") : null;
  box.replaceChildren(
    el("section", { class: "card", "aria-labelledby": "sweeps-title" },
      el("h2", { id: "sweeps-title" }, "Sweeps, newest first"),
      table("sweeps", ["sweep", "status", "progress", "varied", "drive", "created"],
        sweeps.sweeps.map(sweepRow), "No sweeps yet: submit one above.")),
    el("section", { class: "card", "aria-labelledby": "jobs-title" },
      el("h2", { id: "jobs-title" }, "Jobs, newest first"),
      table("jobs", ["job", "status", "progress", "drive", "Sp", "", "created"],
        jobs.jobs.map(jobRow), "No jobs yet.")));
  const again = focused && box.querySelector(`a[href="${CSS.escape(focused)}"]`);
  if (again) again.focus();
  followLists(box, generation, sweeps.sweeps, jobs.jobs);
}

// Follows the unfinished sweeps and jobs on screen (at most MAX_STREAMS
// at once, the previous drawing's streams closed) and redraws the lists
// when one of them ends.
function followLists(box, generation, sweeps, jobs) {
  if (listState.streams) listState.streams.abort();
  const streams = new AbortController();
  listState.streams = streams;
  const open = [
    ...sweeps.filter((s) => !TERMINAL.includes(s.status)).map((s) => ["sweeps", s.id]),
    ...jobs.filter((j) => !TERMINAL.includes(j.status) && !j.sweep_id).map((j) => ["jobs", j.id]),
  ].slice(0, MAX_STREAMS);
  for (const [kind, id] of open) {
    const row = box.querySelector(`#${kind} tr[data-id="${CSS.escape(id)}"]`);
    if (!row) continue;
    followEvents(`/v1/${kind}/${encodeURIComponent(id)}/events`, (name, data) => {
      const v = JSON.parse(data);
      if (kind === "sweeps") {
        setStatus(row.querySelector(".status"), v.status);
        setProgress(row.querySelector(".progress"), v.progress.done, v.progress.total);
      } else if (name === "progress") {
        setStatus(row.querySelector(".status"), "running");
        row.querySelector("progress").value = v.fraction;
        row.querySelector(".progress-text").textContent = `${Math.round(v.fraction * 100)} %`;
      }
      if (name === "end") refreshLists(box, generation).catch(() => {});
    }, streams.signal).catch(() => {});
  }
}

// ---------------------------------------------------------------------------
// A sweep's page.

function plotFigure(y) {
  return el("figure", { id: `plot-${y}` },
    el("div", { class: "plot-body", role: "img", "aria-label": `${y} against the varied parameter` },
      el("p", { class: "muted" }, "Plot appears as points finish.")),
    el("figcaption", {}, `${y === "velocity" ? "Velocity (filament lengths per cycle)" : "Efficiency"}, with error bars; the linear theory dashed in a sweep over Sp.`));
}

async function drawPlot(id, y) {
  const r = await request(`/v1/sweeps/${encodeURIComponent(id)}/plot.svg?y=${y}`);
  // Two plots share the page: keep their clip-path ids apart.
  const text = (await r.text()).replaceAll("plot-area", `plot-area-${y}`);
  const svg = new DOMParser().parseFromString(text, "image/svg+xml").documentElement;
  if (svg.nodeName !== "svg") throw new Error("the plot is not SVG");
  svg.removeAttribute("width");
  svg.removeAttribute("height");
  document.querySelector(`#plot-${y} .plot-body`).replaceChildren(document.importNode(svg, true));
}

function pointRows(view) {
  const key = varied(view.vary);
  return view.rows.map((r) => el("tr", { "data-job": r.job_id },
    el("td", { class: "num" }, r.index),
    el("td", {}, el("a", { href: `/jobs/${encodeURIComponent(r.job_id)}` }, r.job_id)),
    el("td", {}, statusBadge(r.status)),
    el("td", { class: "num" }, fmt(r[key])),
    el("td", { class: "num" }, fmt(r.velocity), r.velocity_error !== undefined ? ` ± ${fmt(r.velocity_error, 2)}` : ""),
    el("td", { class: "num" }, fmt(r.efficiency), r.efficiency_error !== undefined ? ` ± ${fmt(r.efficiency_error, 2)}` : ""),
    el("td", {}, r.error || "")));
}

async function downloadCsv(id) {
  const r = await request(`/v1/sweeps/${encodeURIComponent(id)}?format=csv`);
  const url = URL.createObjectURL(await r.blob());
  const a = el("a", { href: url, download: `${id}.csv` });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}

function actionButton(id, label, cls, act) {
  const b = el("button", { type: "button", id, class: cls });
  b.textContent = label;
  b.addEventListener("click", async () => {
    b.disabled = true;
    try {
      await act();
    } catch (e) {
      if (!(e instanceof ApiError && e.status === 401)) {
        document.getElementById("action-error").textContent = e.message;
      }
    } finally {
      b.disabled = false;
      const status = document.querySelector("#sweep-status, #job-status");
      if (status) syncButtons(status.textContent);
    }
  });
  return b;
}

async function sweepPage(id) {
  let view;
  try {
    view = await getJson(`/v1/sweeps/${encodeURIComponent(id)}`);
  } catch (e) {
    return setPage("sweep", el("h1", {}, `Sweep ${id}`), failure(e));
  }
  const key = varied(view.vary);
  const rowsBody = el("tbody", {}, pointRows(view));
  setPage(`sweep ${id}`,
    el("p", {}, el("a", { href: "/" }, "← All sweeps and jobs")),
    el("h1", {}, `Sweep ${id}`),
    el("section", { class: "card" },
      el("dl", { class: "facts" },
        el("dt", {}, "status"), el("dd", {}, statusBadge(view.status, "sweep-status")),
        el("dt", {}, "progress"), el("dd", {}, progressCell(view.progress.done, view.progress.total, "sweep-progress")),
        el("dt", {}, "varied"), el("dd", {}, describeVary(view.vary)),
        el("dt", {}, "drive"), el("dd", {}, describeDrive(view.base.drive)),
        el("dt", {}, "created"), el("dd", {}, when(view.created_at))),
      el("div", { class: "actions" },
        actionButton("download-csv", "Download CSV", "secondary", () => downloadCsv(id)),
        actionButton("cancel-sweep", "Cancel", "secondary", async () => {
          await postJson(`/v1/sweeps/${encodeURIComponent(id)}/cancel`);
        }),
        actionButton("delete-sweep", "Delete", "danger", async () => {
          if (!confirm(`Delete sweep ${id} and its ${view.rows.length} points?`)) return;
          await request(`/v1/sweeps/${encodeURIComponent(id)}`, { method: "DELETE" });
          location.assign("/");
        })),
      el("p", { class: "error", id: "action-error", role: "alert" })),
    el("section", { class: "card plots" }, plotFigure("velocity"), plotFigure("efficiency")),
    el("section", { class: "card", "aria-labelledby": "points-title" },
      el("h2", { id: "points-title" }, "Points"),
      el("div", { class: "table-wrap" }, el("table", { id: "points" },
        el("thead", {}, el("tr", {}, ["#", "job", "status", key, "velocity", "efficiency", "error"]
          .map((h) => el("th", { scope: "col" }, h)))), rowsBody))));
  syncButtons(view.status);
  let shown = -1;
  const redraw = async (done) => {
    if (done === shown) return;
    shown = done;
    const fresh = await getJson(`/v1/sweeps/${encodeURIComponent(id)}`);
    rowsBody.replaceChildren(...pointRows(fresh));
    if (fresh.rows.some((r) => r.status === "succeeded")) {
      await Promise.all([drawPlot(id, "velocity"), drawPlot(id, "efficiency")]);
    }
  };
  await redraw(view.progress.done);
  followEvents(`/v1/sweeps/${encodeURIComponent(id)}/events`, (name, data) => {
    const v = JSON.parse(data);
    setStatus(document.getElementById("sweep-status"), v.status);
    setProgress(document.getElementById("sweep-progress"), v.progress.done, v.progress.total);
    syncButtons(v.status);
    redraw(v.progress.done).catch(showActionError);
  }).catch(showActionError);
}

function showActionError(e) {
  if (e instanceof ApiError && e.status === 401) return;
  const box = document.getElementById("action-error");
  if (box) box.textContent = e.message;
}

// ---------------------------------------------------------------------------
// A job's page.

function factsOf(obj, keys) {
  return el("dl", { class: "facts" }, keys.filter((k) => obj && obj[k] !== undefined && typeof obj[k] !== "object")
    .flatMap((k) => [el("dt", {}, k), el("dd", { class: "num" }, fmt(obj[k], 6))]));
}

function resultSection(job) {
  if (job.error) {
    return el("section", { class: "card", id: "job-result" }, el("h2", {}, "Error"),
      notice(`${job.error.code}: ${job.error.message}`, true));
  }
  if (!job.result) return el("section", { class: "card", id: "job-result" }, el("h2", {}, "Result"),
    el("p", { class: "muted" }, "No result yet."));
  const r = job.result;
  const est = r.error_estimate;
  return el("section", { class: "card", id: "job-result" },
    el("h2", {}, "Result"),
    factsOf(r.cycle_averages, ["velocity", "velocity_x", "velocity_y", "axis_angle", "power", "efficiency", "cycles_run", "converged"]),
    el("h2", { class: "sub" }, "Error estimate"),
    est ? el("div", { id: "job-estimate" },
      factsOf(est, ["reported", "velocity", "power", "efficiency", "reason"]),
      est.raw ? el("p", { class: "muted" }, `raw: velocity ${fmt(est.raw.velocity, 6)}, power ${fmt(est.raw.power, 6)}, efficiency ${fmt(est.raw.efficiency, 6)}`) : "")
      : el("p", { class: "muted", id: "job-estimate" }, "Not computed (error_estimate: false)."),
    el("h2", { class: "sub" }, "Numerics"),
    factsOf(r.numerics, ["integrator", "beads", "steps_per_cycle", "dt", "steps", "run_time_s", "max_link_error"]),
    el("details", {}, el("summary", {}, "The whole result (JSON)"), el("pre", {}, JSON.stringify(r, null, 2))));
}

async function drawWaveform(id) {
  const r = await request(`/v1/jobs/${encodeURIComponent(id)}/waveform.svg`);
  const svg = new DOMParser().parseFromString(await r.text(), "image/svg+xml").documentElement;
  if (svg.nodeName !== "svg") throw new Error("the waveform is not SVG");
  svg.removeAttribute("width");
  svg.removeAttribute("height");
  document.querySelector("#waveform .plot-body").replaceChildren(document.importNode(svg, true));
}

async function jobPage(id) {
  let job;
  try {
    job = await getJson(`/v1/jobs/${encodeURIComponent(id)}`);
  } catch (e) {
    return setPage("job", el("h1", {}, `Job ${id}`), failure(e));
  }
  const f = job.progress ? job.progress.fraction : 0;
  const bar = el("span", { id: "job-progress" }, el("progress", { max: 1, value: f, "aria-label": "progress" }),
    el("span", { class: "progress-text" }, `${Math.round(f * 100)} %`));
  const wantsWaveform = !!(job.spec.outputs && job.spec.outputs.waveform);
  setPage(`job ${id}`,
    el("p", {}, el("a", { href: job.sweep_id ? `/sweeps/${encodeURIComponent(job.sweep_id)}` : "/" },
      job.sweep_id ? "← Its sweep" : "← All sweeps and jobs")),
    el("h1", {}, `Job ${id}`),
    el("section", { class: "card" },
      el("dl", { class: "facts" },
        el("dt", {}, "status"), el("dd", {}, statusBadge(job.status, "job-status")),
        el("dt", {}, "progress"), el("dd", {}, bar),
        el("dt", {}, "created"), el("dd", {}, when(job.created_at)),
        job.finished_at ? [el("dt", {}, "finished"), el("dd", {}, when(job.finished_at))] : ""),
      el("div", { class: "actions" },
        actionButton("cancel-job", "Cancel", "secondary", async () => {
          await postJson(`/v1/jobs/${encodeURIComponent(id)}/cancel`);
          location.reload();
        }),
        job.sweep_id ? "" : actionButton("delete-job", "Delete", "danger", async () => {
          if (!confirm(`Delete job ${id}?`)) return;
          await request(`/v1/jobs/${encodeURIComponent(id)}`, { method: "DELETE" });
          location.assign("/");
        })),
      el("p", { class: "error", id: "action-error", role: "alert" })),
    el("section", { class: "card" }, el("h2", {}, "Spec"), el("pre", { id: "job-spec" }, JSON.stringify(job.spec, null, 2))),
    resultSection(job),
    wantsWaveform ? el("section", { class: "card" }, el("figure", { id: "waveform" },
      el("div", { class: "plot-body", role: "img", "aria-label": "stroboscopic waveform over the last cycle" },
        el("p", { class: "muted" }, "The waveform appears when the job has succeeded.")),
      el("figcaption", {}, "Stroboscopic snapshots over the last cycle, coloured by phase."))) : "");
  syncButtons(job.status);
  if (job.status === "succeeded" && wantsWaveform) await drawWaveform(id).catch(showActionError);
  if (TERMINAL.includes(job.status)) return;
  followEvents(`/v1/jobs/${encodeURIComponent(id)}/events`, (name, data) => {
    const v = JSON.parse(data);
    if (name === "progress") {
      setStatus(document.getElementById("job-status"), "running");
      bar.querySelector("progress").value = v.fraction;
      bar.querySelector(".progress-text").textContent = `${Math.round(v.fraction * 100)} %`;
    } else if (name === "end") {
      jobPage(id);
    }
  }).catch(showActionError);
}

// ---------------------------------------------------------------------------

function route() {
  const path = location.pathname;
  let m;
  if ((m = path.match(/^\/sweeps\/([^/]+)$/))) return sweepPage(decodeURIComponent(m[1]));
  if ((m = path.match(/^\/jobs\/([^/]+)$/))) return jobPage(decodeURIComponent(m[1]));
  return listPage();
}

document.addEventListener("DOMContentLoaded", () => {
  setUpTokenPrompt();
  route().catch((e) => {
    if (!(e instanceof ApiError && e.status === 401)) main().append(notice(`Error: ${e.message}`, true));
  });
});
