// The gyrosyn results page (docs/service.md#results-page), started by shell.js. Plain DOM, no
// framework. Every value that comes from a job (rotor names, messages, numbers) is inserted as
// text (text nodes, textContent, attribute values), never parsed as HTML.
//
// Views by path: "/" job list + submit form, "/jobs/<id>" one job, "/compare?ids=a,b,…" finished
// jobs side by side with a γ-vs-order plot. Every request carries the bearer token (if any).
(function () {
  'use strict';
  const shell = window.gyrosynShell;
  const app = document.getElementById('app');
  const SVG = 'http://www.w3.org/2000/svg';

  // --- DOM helpers (text only) ------------------------------------------------------------------

  /// el('td', {class: 'num', title: t}, 'text', node, …): strings become text nodes.
  function el(tag, attrs, ...children) {
    const node = document.createElement(tag);
    setAttrs(node, attrs);
    append(node, children);
    return node;
  }
  function svg(tag, attrs, ...children) {
    const node = document.createElementNS(SVG, tag);
    setAttrs(node, attrs);
    append(node, children);
    return node;
  }
  function setAttrs(node, attrs) {
    for (const [k, v] of Object.entries(attrs || {})) {
      if (v === undefined || v === null || v === false) continue;
      if (k.startsWith('on')) node.addEventListener(k.slice(2), v);
      else node.setAttribute(k, v === true ? '' : String(v));
    }
  }
  function append(node, children) {
    for (const c of children.flat()) {
      if (c === undefined || c === null || c === false) continue;
      node.appendChild(c instanceof Node ? c : document.createTextNode(String(c)));
    }
  }

  // --- numbers ----------------------------------------------------------------------------------

  function isNum(x) {
    return typeof x === 'number' && isFinite(x);
  }
  /// Shortest text that reads back as the same double (what the server's JSON holds).
  function full(x) {
    return isNum(x) ? String(x) : '';
  }
  function short(x, digits) {
    return isNum(x) ? String(Number(x.toPrecision(digits || 6))) : '';
  }
  function percent(x) {
    return isNum(x) ? (100 * x).toFixed(2) + ' %' : '';
  }

  // --- the API ----------------------------------------------------------------------------------

  class ApiError extends Error {
    constructor(status, message) {
      super(message);
      this.status = status;
    }
  }

  /// fetch with the token; resolves to the parsed JSON of a 2xx answer, rejects with ApiError
  /// carrying the server's {"error"} message otherwise.
  async function api(method, path, body, type) {
    const headers = Object.assign({}, shell.authHeaders());
    if (type) headers['Content-Type'] = type;
    const r = await fetch(path, { method, headers, body, cache: 'no-store' });
    let data = null;
    try {
      data = await r.json();
    } catch (e) {
      data = null;
    }
    if (r.status === 401) {
      shell.forget();
      shell.showLogin((data && data.error) || 'The server wants a token.');
      throw new ApiError(401, (data && data.error) || 'unauthorised');
    }
    if (!r.ok) throw new ApiError(r.status, (data && data.error) || 'HTTP ' + r.status);
    return { status: r.status, data };
  }

  /// An artefact as a blob: URL (images and downloads must carry the token too).
  const blobUrls = new Map();
  async function artefactUrl(id, name) {
    const key = id + '/' + name;
    if (blobUrls.has(key)) return blobUrls.get(key);
    const r = await fetch('/v1/jobs/' + id + '/' + encodeURIComponent(name), {
      headers: shell.authHeaders(),
      cache: 'no-store',
    });
    if (!r.ok) throw new ApiError(r.status, 'HTTP ' + r.status);
    const url = URL.createObjectURL(await r.blob());
    blobUrls.set(key, url);
    return url;
  }

  // --- what a job status says -------------------------------------------------------------------

  function params(job) {
    return job.parameters || {};
  }
  function result(job) {
    return job.result && typeof job.result === 'object' ? job.result : null;
  }
  /// "solve 0.21 s · checks 0.62 s · other 0.03 s" from result.stage_seconds: the SDP solve,
  /// the verification and deployment checks, and the rest of the design (reduction, lower
  /// bound, observers, LQ baseline); '' when the result has none.
  function stages(job) {
    const r = result(job);
    const s = r && r.stage_seconds && typeof r.stage_seconds === 'object' ? r.stage_seconds : null;
    if (!s || !isNum(s.solve)) return '';
    const sum = (keys) => keys.reduce((a, k) => a + (isNum(s[k]) ? s[k] : 0), 0);
    const checks = sum(['nominal_loops', 'verification', 'deployment']);
    const other = sum(['reduction', 'lower_bound', 'observers', 'lq']);
    return 'solve ' + short(s.solve, 3) + ' s · checks ' + short(checks, 3) + ' s · other ' +
      short(other, 3) + ' s';
  }
  function gap(job) {
    const r = result(job);
    if (!r || !isNum(r.gamma) || !isNum(r.gamma_lower_bound) || r.gamma_lower_bound <= 0) return null;
    return (r.gamma - r.gamma_lower_bound) / r.gamma_lower_bound;
  }
  function isoZone(job) {
    const r = result(job);
    return r && r.iso14839 && typeof r.iso14839 === 'object' && r.iso14839.zone !== undefined
      ? String(r.iso14839.zone)
      : '';
  }
  /// "verified", or which check failed; empty until done.
  function verdict(job) {
    const r = result(job);
    if (job.status !== 'done' || !r) return '';
    const failed = [];
    if (r.lmi_ok === false) failed.push('LMIs');
    if (r.reduced_stable === false) failed.push('reduced loop');
    if (r.full_stable === false) failed.push('full loop');
    return failed.length ? 'not verified: ' + failed.join(', ') : 'verified';
  }
  function rotorLabel(job) {
    const name = job.rotor_name || '';
    const source = job.rotor || '';
    if (!name) return source;
    if (name === source || source === name + '.toml') return name;
    return name + ' (' + source + ')';
  }
  function statusText(job) {
    if (job.status !== 'running') return job.status;
    const p = job.progress || {};
    let s = 'running: ' + (p.stage || '');
    if (p.stage === 'solving' && p.iteration) {
      s += ' (' + (p.phase ? p.phase + ' ' : '') + 'iteration ' + p.iteration;
      if (isNum(p.gap) && p.gap > 0) s += ', gap ' + p.gap.toExponential(2);
      s += ')';
    }
    return s;
  }
  function seconds(job) {
    const t = job.timings || {};
    return isNum(t.run_seconds) ? t.run_seconds : null;
  }
  function submitted(job) {
    return (job.timings && job.timings.submitted_at) || '';
  }
  function order(job) {
    const r = result(job);
    return r && isNum(r.states) ? r.states : null;
  }

  /// The list's columns: header, value for sorting, cell text, numeric.
  const COLUMNS = [
    { key: 'id', title: 'id', value: (j) => j.id },
    { key: 'rotor', title: 'rotor', value: rotorLabel },
    { key: 'r', title: 'r', value: (j) => params(j).modes_per_plane, num: true },
    { key: 'grid', title: 'grid', value: (j) => params(j).grid_points, num: true },
    { key: 'solver', title: 'solver', value: (j) => params(j).solver },
    { key: 'status', title: 'status', value: statusText },
    { key: 'gamma', title: 'γ', value: (j) => (result(j) || {}).gamma, text: (v) => short(v), num: true },
    {
      key: 'bound',
      title: 'bound',
      value: (j) => (result(j) || {}).gamma_lower_bound,
      text: (v) => short(v),
      num: true,
    },
    { key: 'gap', title: 'gap', value: gap, text: percent, num: true },
    { key: 'verdict', title: 'verdict', value: verdict },
    { key: 'zone', title: 'ISO zone', value: isoZone },
    { key: 'seconds', title: 'seconds', value: seconds, text: (v) => short(v, 3), num: true },
    { key: 'submitted', title: 'submitted', value: submitted },
  ];

  function compareValues(a, b, num) {
    const missingA = a === undefined || a === null || a === '';
    const missingB = b === undefined || b === null || b === '';
    if (missingA || missingB) return missingA === missingB ? 0 : missingA ? 1 : -1;
    if (num) return a - b;
    return String(a).localeCompare(String(b));
  }

  // --- the job list -----------------------------------------------------------------------------

  const SORT_KEY = 'gyrosyn.sort';
  let sort = JSON.parse(sessionStorage.getItem(SORT_KEY) || '{"key":"submitted","dir":-1}');
  const selected = new Set();

  async function listView() {
    document.title = 'gyrosyn jobs';
    const submitBox = submitForm();
    const tableBox = el('section', { id: 'jobs' }, el('h2', {}, 'Jobs'));
    const compareButton = el('button', { id: 'compare', type: 'button', disabled: true }, 'Compare selected');
    const listError = el('p', { id: 'list-error', class: 'error', role: 'alert' });
    const table = el('table', { id: 'job-table' });
    tableBox.append(
      el('p', {}, compareButton, ' ', el('span', { class: 'hint' }, 'select two or more finished jobs')),
      listError,
      table
    );
    app.replaceChildren(submitBox, tableBox);
    compareButton.addEventListener('click', () => {
      location.href = '/compare?ids=' + [...selected].join(',');
    });

    let jobs = [];
    function updateCompare() {
      const done = jobs.filter((j) => selected.has(j.id) && j.status === 'done');
      compareButton.disabled = done.length < 2;
    }
    function render() {
      const col = COLUMNS.find((c) => c.key === sort.key) || COLUMNS[0];
      const rows = jobs.slice().sort((a, b) => sort.dir * compareValues(col.value(a), col.value(b), col.num));
      const head = el(
        'tr',
        {},
        el('th', {}, ''),
        COLUMNS.map((c) =>
          el(
            'th',
            {
              'data-key': c.key,
              'aria-sort': c.key === sort.key ? (sort.dir > 0 ? 'ascending' : 'descending') : 'none',
              class: 'sortable',
              onclick: () => {
                sort = { key: c.key, dir: sort.key === c.key ? -sort.dir : 1 };
                sessionStorage.setItem(SORT_KEY, JSON.stringify(sort));
                render();
              },
            },
            c.title,
            c.key === sort.key ? (sort.dir > 0 ? ' ▲' : ' ▼') : ''
          )
        )
      );
      const body = rows.map((j) =>
        el(
          'tr',
          { 'data-id': j.id, class: 'status-' + j.status },
          el(
            'td',
            {},
            el('input', {
              type: 'checkbox',
              class: 'select',
              'aria-label': 'select ' + j.id,
              checked: selected.has(j.id),
              disabled: j.status !== 'done',
              onchange: (e) => {
                if (e.target.checked) selected.add(j.id);
                else selected.delete(j.id);
                updateCompare();
              },
            })
          ),
          COLUMNS.map((c) => {
            const v = c.value(j);
            const text = c.text ? c.text(v) : v === undefined || v === null ? '' : String(v);
            const cell = el('td', { class: 'col-' + c.key + (c.num ? ' num' : '') });
            if (c.key === 'id') cell.append(el('a', { href: '/jobs/' + j.id }, text));
            else cell.append(text);
            return cell;
          })
        )
      );
      table.replaceChildren(el('thead', {}, head), el('tbody', {}, body));
      if (jobs.length === 0) table.append(el('caption', {}, 'No jobs yet.'));
      updateCompare();
    }
    async function refresh() {
      try {
        jobs = (await api('GET', '/v1/jobs')).data.jobs || [];
        listError.textContent = '';
        render();
      } catch (e) {
        listError.textContent = e.message;
      }
      const busy = jobs.some((j) => j.status === 'queued' || j.status === 'running');
      setTimeout(refresh, busy ? 1000 : 5000);
    }
    await refresh();
  }

  // --- submit -----------------------------------------------------------------------------------

  function submitForm() {
    const error = el('pre', { id: 'submit-error', class: 'error', role: 'alert' });
    async function send(body, type) {
      error.textContent = '';
      try {
        const r = await api('POST', '/v1/jobs', body, type);
        location.href = '/jobs/' + r.data.id;
      } catch (e) {
        error.textContent = e.message;
      }
    }

    // A job file, pasted or uploaded (TOML or JSON: JSON when it starts with '{').
    const text = el('textarea', {
      id: 'job-text',
      rows: 8,
      cols: 70,
      spellcheck: 'false',
      placeholder: '[reduction]\nmodes_per_plane = 2\n\n[synthesis]\ngrid_points = 11\nsolver = "fast"',
    });
    const file = el('input', { id: 'job-file', type: 'file', accept: '.toml,.json,text/plain' });
    file.addEventListener('change', () => {
      const f = file.files[0];
      if (!f) return;
      f.text().then((t) => {
        text.value = t;
      });
    });
    const fileForm = el(
      'form',
      { id: 'file-form' },
      el('h3', {}, 'Job file (TOML or JSON)'),
      el('p', {}, el('label', {}, 'Upload ', file)),
      el('p', {}, el('label', { for: 'job-text' }, 'or paste:')),
      text,
      el('p', {}, el('button', { id: 'submit-file', type: 'submit' }, 'Submit job file'))
    );
    fileForm.addEventListener('submit', (e) => {
      e.preventDefault();
      const body = text.value;
      const json = body.trimStart().startsWith('{');
      send(body, json ? 'application/json' : 'application/toml');
    });

    // A shipped rotor with r, grid and solver.
    const rotor = el('select', { id: 'quick-rotor' });
    const solver = el('select', { id: 'quick-solver' });
    const r = el('input', { id: 'quick-r', type: 'number', min: 1, step: 1, value: 3 });
    const grid = el('input', { id: 'quick-grid', type: 'number', min: 2, step: 1, value: 21 });
    api('GET', '/v1/catalog')
      .then((c) => {
        rotor.replaceChildren(...(c.data.rotors || []).map((n) => el('option', { value: n }, n)));
        solver.replaceChildren(...(c.data.solvers || []).map((n) => el('option', { value: n }, n)));
        solver.value = (c.data.solvers || []).includes('ipopt') ? 'ipopt' : solver.value;
      })
      .catch((e) => {
        error.textContent = e.message;
      });
    const quickForm = el(
      'form',
      // novalidate: the server checks the values and its message names the job key.
      { id: 'quick-form', novalidate: true },
      el('h3', {}, 'Shipped rotor'),
      el(
        'p',
        {},
        el('label', {}, 'rotor ', rotor),
        ' ',
        el('label', {}, 'r (modes per plane) ', r),
        ' ',
        el('label', {}, 'grid points ', grid),
        ' ',
        el('label', {}, 'solver ', solver)
      ),
      el('p', {}, el('button', { id: 'submit-quick', type: 'submit' }, 'Submit'))
    );
    quickForm.addEventListener('submit', (e) => {
      e.preventDefault();
      // Numbers as typed: the server checks them and names the key when they are wrong.
      const number = (input) => (input.value.trim() === '' ? input.value : Number(input.value));
      const job = {
        rotor: rotor.value,
        reduction: { modes_per_plane: number(r) },
        synthesis: { grid_points: number(grid), solver: solver.value },
      };
      send(JSON.stringify(job), 'application/json');
    });

    return el(
      'section',
      { id: 'submit' },
      el('h2', {}, 'Submit a job'),
      el('div', { class: 'forms' }, quickForm, fileForm),
      error
    );
  }

  // --- one job ----------------------------------------------------------------------------------

  /// [["synthesis.grid_points", 21], …] of a nested object.
  function flatten(obj, prefix, out) {
    for (const [k, v] of Object.entries(obj || {})) {
      const key = prefix ? prefix + '.' + k : k;
      if (v && typeof v === 'object' && !Array.isArray(v)) flatten(v, key, out);
      else out.push([key, Array.isArray(v) ? JSON.stringify(v) : v]);
    }
    return out;
  }

  function keyValueTable(id, rows) {
    return el(
      'table',
      { id, class: 'kv' },
      el(
        'tbody',
        {},
        rows
          .filter(([, v]) => v !== undefined && v !== null && v !== '')
          .map(([k, v, cellId]) =>
          el('tr', {}, el('th', {}, k), el('td', { id: cellId }, v === undefined || v === null ? '' : String(v)))
        )
      )
    );
  }

  async function jobView(id) {
    document.title = 'gyrosyn job ' + id;
    const head = el('h2', {}, 'Job ', el('span', { id: 'job-id' }, id));
    const status = el('p', { id: 'job-status' });
    const message = el('pre', { id: 'job-error', class: 'error', role: 'alert' });
    const cancel = el('button', { id: 'cancel', type: 'button', hidden: true }, 'Cancel job');
    const cancelNote = el('span', { id: 'cancel-note' });
    const summary = el('section', { id: 'summary' });
    const paramsBox = el('section', { id: 'parameters' });
    const plots = el('section', { id: 'plots' });
    const files = el('section', { id: 'artefacts' });
    app.replaceChildren(head, status, el('p', {}, cancel, ' ', cancelNote), message, summary, plots, files, paramsBox);

    cancel.addEventListener('click', async () => {
      cancel.disabled = true;
      try {
        const r = await api('DELETE', '/v1/jobs/' + id);
        cancelNote.textContent = r.status === 202 ? 'stopping…' : 'cancelled';
      } catch (e) {
        cancelNote.textContent = e.message;
      }
      refresh();
    });

    let shownArtefacts = '';
    let shownParams = false;
    let timer = null;
    async function refresh() {
      clearTimeout(timer);
      let job;
      try {
        job = (await api('GET', '/v1/jobs/' + id)).data;
      } catch (e) {
        status.textContent = '';
        message.textContent = e.message;
        return;
      }
      status.replaceChildren(
        'status: ',
        el('strong', { id: 'status-text', class: 'status-' + job.status }, statusText(job)),
        job.progress && job.progress.message && job.status === 'running' ? ' — ' + job.progress.message : ''
      );
      message.textContent = job.error || '';
      cancel.hidden = !(job.status === 'queued' || job.status === 'running');
      cancel.disabled = false;

      const r = result(job) || {};
      const solver = r.solver || {};
      const g = gap(job);
      summary.replaceChildren(
        el('h3', {}, 'Result'),
        keyValueTable('result', [
          ['rotor', rotorLabel(job), 'rotor'],
          ['γ', full(r.gamma), 'gamma'],
          ['lower bound γ_lb', full(r.gamma_lower_bound), 'gamma-bound'],
          ['gap (γ − γ_lb)/γ_lb', g === null ? '' : percent(g), 'gap'],
          ['controller order', r.states, 'states'],
          ['verdict', verdict(job), 'verdict'],
          ['LMIs hold on the dense grid', r.lmi_ok, 'lmi-ok'],
          ['reduced loop stable', r.reduced_stable, 'reduced-stable'],
          ['full-order loop stable', r.full_stable, 'full-stable'],
          ['ISO 14839 zone', isoZone(job), 'iso-zone'],
          ['solver', [solver.name, solver.status].filter(Boolean).join(', '), 'solver'],
          ['solver iterations', solver.iterations, 'iterations'],
          ['run seconds', short(seconds(job), 4), 'seconds'],
          ['where the time went', stages(job), 'stages'],
          ['submitted', submitted(job), 'submitted'],
          ['attempts', job.attempts, 'attempts'],
        ])
      );

      const artefacts = job.artefacts || [];
      if (artefacts.join(',') !== shownArtefacts) {
        shownArtefacts = artefacts.join(',');
        renderArtefacts(id, artefacts, plots, files);
      }
      if (!shownParams && artefacts.includes('job.json')) {
        shownParams = true;
        renderParameters(id, paramsBox);
      }
      if (job.status === 'queued' || job.status === 'running') timer = setTimeout(refresh, 700);
    }
    await refresh();
  }

  function renderArtefacts(id, artefacts, plots, files) {
    const pngs = artefacts.filter((n) => n.endsWith('.png'));
    plots.replaceChildren(el('h3', {}, 'Plots'), pngs.length ? '' : el('p', {}, 'No plots yet.'));
    for (const name of pngs) {
      const img = el('img', { alt: name, 'data-artefact': name });
      plots.append(el('figure', {}, img, el('figcaption', {}, name)));
      artefactUrl(id, name)
        .then((u) => {
          img.src = u;
        })
        .catch((e) => {
          img.alt = name + ': ' + e.message;
        });
    }
    files.replaceChildren(
      el('h3', {}, 'Files'),
      el(
        'ul',
        { id: 'artefact-list' },
        artefacts.map((name) => {
          const a = el('a', { href: '/v1/jobs/' + id + '/' + name, download: name, 'data-artefact': name }, name);
          a.addEventListener('click', async (e) => {
            if (!shell.token()) return; // a plain link works without a token
            e.preventDefault();
            try {
              const link = el('a', { href: await artefactUrl(id, name), download: name });
              document.body.appendChild(link);
              link.click();
              link.remove();
            } catch (err) {
              a.title = err.message;
            }
          });
          return el('li', {}, a);
        })
      )
    );
  }

  async function renderParameters(id, box) {
    try {
      const r = await fetch('/v1/jobs/' + id + '/job.json', { headers: shell.authHeaders(), cache: 'no-store' });
      const doc = await r.json();
      const rows = flatten(doc.job || {}, '', []);
      rows.push(['rotor (as submitted)', doc.rotor_source === 'inline' ? 'inline rotor file' : doc.rotor_source]);
      box.replaceChildren(el('h3', {}, 'Parameters'), keyValueTable('parameter-table', rows));
    } catch (e) {
      box.replaceChildren(el('h3', {}, 'Parameters'), el('p', { class: 'error' }, String(e.message)));
    }
  }

  // --- compare ----------------------------------------------------------------------------------

  async function compareView(ids) {
    document.title = 'gyrosyn: compare';
    const error = el('p', { id: 'compare-error', class: 'error', role: 'alert' });
    app.replaceChildren(el('h2', {}, 'Compare jobs'), error);
    const jobs = [];
    for (const id of ids) {
      try {
        jobs.push((await api('GET', '/v1/jobs/' + id)).data);
      } catch (e) {
        error.append(id + ': ' + e.message + ' ');
      }
    }
    const done = jobs.filter((j) => j.status === 'done' && result(j));
    if (done.length < 2) {
      error.append('Select two or more finished jobs to compare.');
      return;
    }
    const rows = [
      ['rotor', rotorLabel],
      ['r', (j) => params(j).modes_per_plane],
      ['grid', (j) => params(j).grid_points],
      ['solver', (j) => params(j).solver],
      ['controller order', order],
      ['γ', (j) => full(result(j).gamma)],
      ['lower bound', (j) => full(result(j).gamma_lower_bound)],
      ['gap', (j) => percent(gap(j))],
      ['verdict', verdict],
      ['ISO zone', isoZone],
      ['seconds', (j) => short(seconds(j), 4)],
      ['submitted', submitted],
    ];
    const table = el(
      'table',
      { id: 'compare-table' },
      el('thead', {}, el('tr', {}, el('th', {}, ''), done.map((j) => el('th', {}, el('a', { href: '/jobs/' + j.id }, j.id))))),
      el(
        'tbody',
        {},
        rows.map(([label, f]) => {
          return el(
            'tr',
            {},
            el('th', {}, label),
            done.map((j) => {
              const v = f(j);
              return el('td', {}, v === undefined || v === null ? '' : String(v));
            })
          );
        })
      )
    );
    app.append(table, el('h3', {}, 'γ against controller order'), gammaPlot(done));
  }

  /// γ (filled) and its lower bound (open) against the controller order, one line per rotor,
  /// solver and grid, drawn as SVG.
  function gammaPlot(jobs) {
    const W = 640,
      H = 360,
      L = 70,
      R = 20,
      T = 20,
      B = 50;
    const pts = jobs.map((j) => ({ x: order(j), y: result(j).gamma, lb: result(j).gamma_lower_bound, job: j }));
    const ys = pts.flatMap((p) => [p.y, p.lb]).filter(isNum);
    const xs = pts.map((p) => p.x).filter(isNum);
    let [x0, x1] = [Math.min(...xs), Math.max(...xs)];
    let [y0, y1] = [Math.min(...ys), Math.max(...ys)];
    if (x0 === x1) [x0, x1] = [x0 - 1, x1 + 1];
    if (y0 === y1) [y0, y1] = [y0 * 0.9, y1 * 1.1 + 1e-12];
    const pad = 0.05 * (y1 - y0);
    [y0, y1] = [y0 - pad, y1 + pad];
    const sx = (x) => L + ((x - x0) / (x1 - x0)) * (W - L - R);
    const sy = (y) => T + (1 - (y - y0) / (y1 - y0)) * (H - T - B);
    const root = svg('svg', {
      id: 'gamma-plot',
      viewBox: '0 0 ' + W + ' ' + H,
      width: W,
      height: H,
      role: 'img',
      'aria-label': 'gamma against controller order',
    });
    root.append(
      svg('rect', { x: L, y: T, width: W - L - R, height: H - T - B, class: 'frame' }),
      svg('text', { x: (L + W - R) / 2, y: H - 10, 'text-anchor': 'middle' }, 'controller order (states)'),
      svg('text', { x: 16, y: (T + H - B) / 2, transform: 'rotate(-90 16 ' + (T + H - B) / 2 + ')', 'text-anchor': 'middle' }, 'γ')
    );
    for (let k = 0; k <= 4; ++k) {
      const y = y0 + (k / 4) * (y1 - y0);
      root.append(svg('text', { x: L - 6, y: sy(y) + 4, 'text-anchor': 'end', class: 'tick' }, short(y, 4)));
    }
    for (const x of [...new Set(xs)]) {
      root.append(svg('text', { x: sx(x), y: H - B + 16, 'text-anchor': 'middle', class: 'tick' }, String(x)));
    }
    const groups = new Map();
    for (const p of pts) {
      const key = [rotorLabel(p.job), params(p.job).solver, params(p.job).grid_points].join(' · ');
      if (!groups.has(key)) groups.set(key, []);
      groups.get(key).push(p);
    }
    let g = 0;
    for (const [key, list] of groups) {
      list.sort((a, b) => a.x - b.x);
      const cls = 'series-' + (g % 6);
      root.append(svg('polyline', { class: 'line ' + cls, points: list.map((p) => sx(p.x) + ',' + sy(p.y)).join(' ') }));
      for (const p of list) {
        root.append(
          svg('circle', { class: 'point ' + cls, cx: sx(p.x), cy: sy(p.y), r: 4 }, svg('title', {}, p.job.id + ': γ = ' + full(p.y))),
          isNum(p.lb)
            ? svg('circle', { class: 'bound ' + cls, cx: sx(p.x), cy: sy(p.lb), r: 4 }, svg('title', {}, p.job.id + ': γ_lb = ' + full(p.lb)))
            : null
        );
      }
      root.append(svg('text', { x: L + 8, y: T + 16 + 16 * g, class: 'legend ' + cls }, '● ' + key));
      ++g;
    }
    root.append(svg('text', { x: W - R - 8, y: T + 16, 'text-anchor': 'end', class: 'legend' }, '● γ   ○ lower bound'));
    return root;
  }

  // --- header and routing -----------------------------------------------------------------------

  async function health() {
    try {
      const h = (await api('GET', '/v1/health')).data;
      document.getElementById('health').textContent =
        h.workers + ' workers · ' + h.queued + ' queued · ' + h.running + ' running · ' + h.done + ' done';
    } catch (e) {
      document.getElementById('health').textContent = '';
    }
  }

  health();
  const path = location.pathname;
  const jobMatch = /^\/jobs\/([0-9a-f]{16})$/.exec(path);
  if (jobMatch) {
    jobView(jobMatch[1]);
  } else if (path === '/compare') {
    const ids = (new URLSearchParams(location.search).get('ids') || '').split(',').filter((s) => /^[0-9a-f]{16}$/.test(s));
    compareView(ids);
  } else if (path === '/') {
    listView();
  } else {
    app.replaceChildren(el('p', { class: 'error' }, 'No such page: ', path));
  }
})();
