// The served workbench's page: the panel's controls post the selection to
// the server, which refits (the window's path) and logs to the stream the
// embedded Rerun viewer shows; the numbers come back as JSON. No build
// step, no dependencies. Every client shares one selection: a change made
// elsewhere shows up within a poll.
"use strict";

const client = Math.random().toString(36).slice(2, 12);
const $ = (id) => document.getElementById(id);
let state = null;          // the last state from the server
let shownGeneration = -1;  // the generation the controls show
let fig4Key = null;
let posting = 0;

const mm = (m) => (m * 1e3).toFixed(2);

function showError(message) {
  const el = $("error");
  el.hidden = !message;
  el.textContent = message || "";
}

async function api(path, options = {}) {
  const response = await fetch(path, {
    ...options,
    headers: { "X-Warpbench-Client": client, ...(options.headers || {}) },
  });
  const body = await response.json();
  if (!response.ok) throw new Error(body.error || response.statusText);
  return body;
}

// POSTs `body` to `path` and shows the state it answers, or its error.
async function send(path, body) {
  posting += 1;
  try {
    render(await api(path, {
      method: "POST",
      headers: { "Content-Type": "application/json" },
      body: JSON.stringify(body),
    }));
    showError(null);
  } catch (e) {
    showError(String(e.message || e));
    await poll();
  } finally {
    posting -= 1;
  }
}

async function post(change) {
  $("busy").hidden = false;
  await send("/api/selection", change);
}

function option(select, value, label) {
  const o = document.createElement("option");
  o.value = value;
  o.textContent = label;
  select.appendChild(o);
}

function buildChoosers(study) {
  const models = $("models");
  if (!models.childElementCount) {
    for (const m of study.models) {
      const row = document.createElement("label");
      row.className = "radio";
      row.innerHTML = `<input type="radio" name="model" value="${m.name}">` +
        `<span>${m.label}</span><span class="swatch" style="background:${m.colour}"></span>`;
      row.querySelector("input").addEventListener("change", () => post({ model: m.name }));
      models.appendChild(row);
    }
    for (const t of study.tests) {
      const row = document.createElement("label");
      row.className = "radio";
      row.innerHTML = `<input type="radio" name="test" value="${t.number}">` +
        `<span>Test ${t.number}: ${t.description}</span>`;
      row.querySelector("input").addEventListener("change", () => post({ test: t.number }));
      $("tests").appendChild(row);
    }
    const subject = $("subject");
    for (const id of Object.keys(study.subjects)) option(subject, id, id);
  }
}

function fillRecordings(study, selection) {
  const select = $("recording");
  const names = study.subjects[selection.subject] || [];
  if (select.dataset.subject !== selection.subject) {
    select.innerHTML = "";
    for (const n of names) option(select, n, n);
    select.dataset.subject = selection.subject;
  }
}

function setControls(selection) {
  $("subject").value = selection.subject;
  $("recording").value = selection.recording;
  for (const input of document.querySelectorAll("input[name=model]")) input.checked = input.value === selection.model;
  for (const input of document.querySelectorAll("input[name=test]")) input.checked = Number(input.value) === selection.test;
  for (const key of ["segment_s", "trim_start_s", "trim_end_s"]) {
    if (document.activeElement !== $(key)) $(key).value = selection[key];
    $(key + "_out").textContent = Number(selection[key]).toFixed(2);
  }
  $("centred").checked = selection.centred;
  $("trim_auto").checked = selection.trim === "auto";
}

function table(el, header, rows) {
  el.innerHTML = "";
  const head = el.insertRow();
  for (const h of header) {
    const th = document.createElement("th");
    th.textContent = h;
    head.appendChild(th);
  }
  for (const row of rows) {
    const tr = el.insertRow();
    for (const cell of row) {
      const td = tr.insertCell();
      if (cell instanceof Node) td.appendChild(cell); else td.textContent = cell;
    }
  }
}

// The reach views' robot: an arm from its URDF on the server's disk, or the
// built-in PR2 (`POST /api/robot`); an error names the file and the problem.
async function postRobot(body) {
  $("robot").textContent = "checking the reach…";
  await send("/api/robot", body);
}

function render(s) {
  state = s;
  $("robot").textContent = s.robot ? `reach views: ${s.robot} (the Reach tab)` : "no reach views";
  const study = s.study;
  if (!study || !s.selection) return;
  buildChoosers(study);
  const sel = s.selection;
  const subjects = Object.keys(study.subjects).length;
  const recordings = Object.values(study.subjects).reduce((n, r) => n + r.length, 0);
  $("study").textContent = `${subjects} subjects, ${recordings} recordings (${study.dims}-D)`;
  if (s.generation !== shownGeneration) {
    fillRecordings(study, sel);
    setControls(sel);
    if (shownGeneration >= 0 && s.changed_by && s.changed_by !== client && !posting) {
      const note = $("notice");
      note.hidden = false;
      note.textContent = "another client changed the selection";
      setTimeout(() => { note.hidden = true; }, 4000);
    }
    shownGeneration = s.generation;
  }
  $("busy").hidden = !s.busy;
  // A split the study's design does not allow for this subject is greyed out, the reason on hover.
  for (const input of document.querySelectorAll("input[name=test]")) {
    const why = (s.forbidden_tests || {})[input.value];
    input.disabled = Boolean(why);
    input.closest("label").title = why || "";
  }
  const labels = Object.fromEntries(study.models.map((m) => [m.name, m.label]));
  const names = study.models.map((m) => m.name);
  if (s.refit_error) showError(s.refit_error);
  if (s.recording_error_m) {
    $("recording_title").textContent =
      `Recording ${sel.recording}: error, mm (test ${sel.test})`;
    table($("recording_errors"), ["model", "mm"],
      names.map((n) => [labels[n], mm(s.recording_error_m[n])]));
    $("recording_errors").dataset.generation = s.generation;
  }
  if (s.subject_error_m) {
    $("subject_title").textContent = `Subject ${sel.subject}: mean error per test, mm`;
    table($("subject_errors"), ["", ...names.map((n) => labels[n])],
      Object.entries(s.subject_error_m).map(([t, per]) => [`Test ${t}`, ...names.map((n) => mm(per[n]))]));
    $("subject_errors").dataset.generation = s.generation;
  } else if (s.validation_error) {
    table($("subject_errors"), [`Not validated: ${s.validation_error}`], []);
  }
  $("anova_title").textContent = `Test ${sel.test}: ANOVA and Tukey-Kramer`;
  if (s.skipped) {
    // What the study's design leaves out of the validation, and why.
    const list = $("skipped");
    list.replaceChildren(...s.skipped.map((k) => {
      const li = document.createElement("li");
      li.textContent = k.sentence;
      li.dataset.test = k.test;
      return li;
    }));
    list.closest("section").hidden = s.skipped.length === 0;
    if (!s.anova) {
      const why = s.skipped.find((k) => k.test === sel.test && !k.subject && !k.recording);
      $("anova").textContent = why ? why.sentence : "";
      table($("tukey"), [], []);
    }
  }
  if (s.anova) {
    const a = s.anova;
    $("anova").textContent =
      `F(${a.df_model},${a.df_error}) = ${a.F.toFixed(2)}, p = ${a.p.toFixed(4)}, ` +
      `η² = ${a.eta_squared.toFixed(3)}, partial η² = ${a.partial_eta_squared.toFixed(3)}`;
    table($("tukey"), ["pair", "diff mm", "q", "p", ""],
      a.tukey.map((t) => [`${labels[t.a]} – ${labels[t.b]}`, mm(t.diff_m), t.q.toFixed(2),
        t.p.toFixed(4), t.significant ? "*" : ""]));
  }
  // A 3-D study has Table I and Figs. 9–11 only.
  const spatial = study.dims === 3;
  $("fig4").closest("section").hidden = spatial;
  for (const o of $("figure").options) {
    o.disabled = spatial && !["table1", "fig9", "fig10", "fig11"].includes(o.value);
  }
  if (spatial && $("figure").selectedOptions[0].disabled) $("figure").value = "table1";
  const key = `${sel.segment_s}|${sel.trim_start_s}|${sel.trim_end_s}|${sel.trim}|${sel.centred}|${sel.subject}`;
  if (!spatial && !s.busy && s.subject_error_m && key !== fig4Key) {
    fig4Key = key;
    $("fig4").src = `/api/figure?name=fig4&format=svg&g=${s.generation}`;
  }
  $("download_figure").href =
    `/api/figure?name=${$("figure").value}&format=${$("format").value}&g=${s.generation}`;
  const viewer = $("viewer");
  if (!viewer.src) {
    const host = location.hostname.includes(":") ? `[${location.hostname}]` : location.hostname;
    const data = encodeURIComponent(`rerun+http://${host}:${s.grpc_port}/proxy`);
    viewer.src = `${location.protocol}//${host}:${s.viewer_port}/?url=${data}`;
  }
}

async function poll() {
  try {
    render(await api("/api/state"));
  } catch (e) {
    showError(`the server: ${e.message || e}`);
  }
}

function wire() {
  $("subject").addEventListener("change", (e) => post({ subject: e.target.value }));
  $("recording").addEventListener("change", (e) => post({ recording: e.target.value }));
  for (const key of ["segment_s", "trim_start_s", "trim_end_s"]) {
    $(key).addEventListener("input", (e) => { $(key + "_out").textContent = Number(e.target.value).toFixed(2); });
    $(key).addEventListener("change", (e) => post({ [key]: Number(e.target.value) }));
  }
  $("centred").addEventListener("change", (e) => post({ centred: e.target.checked }));
  $("trim_auto").addEventListener("change", (e) => post({ trim: e.target.checked ? "auto" : "fixed" }));
  for (const id of ["figure", "format"]) $(id).addEventListener("change", () => state && render(state));
  $("robot_show").addEventListener("click", () => {
    const urdf = $("robot_urdf").value.trim();
    if (!urdf) { showError("the robot: give the path of its URDF on the server"); return; }
    postRobot({ urdf, base_link: $("robot_base").value.trim() || null, tip_link: $("robot_tip").value.trim() || null });
  });
  $("robot_builtin").addEventListener("click", () => postRobot({}));
}

wire();
poll();
setInterval(() => { if (!posting) poll(); }, 700);
