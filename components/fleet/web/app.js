// IPT fleet dashboard: vanilla JS, no build step. Polls the monitor's JSON API and renders
// three views: #/ (fleet: vehicles, nodes, recent missions), #/mission/<vehicle>/<id>
// (record, gantry path and particle cloud over the workspace, as in the paper's Figs. 4 and 7)
// and #/node/<id> (battery history, soil records).
'use strict';

let pollPeriodMs = 500;
let polls = 0;
let timer = null;
let selectedIteration = null;  // mission page: null = latest cloud

const $ = (sel) => document.querySelector(sel);
const esc = (v) => String(v === null || v === undefined ? '' : v)
  .replace(/&/g, '&amp;').replace(/</g, '&lt;').replace(/>/g, '&gt;').replace(/"/g, '&quot;');
const fix = (v, n) => (typeof v === 'number' && isFinite(v)) ? v.toFixed(n) : '-';
const mm = (v) => (typeof v === 'number') ? (v * 1000).toFixed(1) : '-';
const phase = (p) => `<span class="phase phase-${esc(p)}" data-phase="${esc(p)}">${esc(p)}</span>`;
const when = (ns) => ns ? new Date(ns / 1e6).toLocaleString() : '-';

function age(s) {
  if (s === undefined || s === null || s < 0) return 'never';
  if (s < 120) return `${s.toFixed(0)} s`;
  if (s < 7200) return `${(s / 60).toFixed(0)} min`;
  if (s < 172800) return `${(s / 3600).toFixed(1)} h`;
  return `${(s / 86400).toFixed(1)} d`;
}

// Bearer token of a monitor with http.token_file: open the page once as .../#token=<token>; the
// token is kept in this tab's sessionStorage and taken out of the address bar (it never reaches
// the server's logs or the history). Without one, a 401 shows a field to paste it into.
const TOKEN_KEY = 'ipt-fleet-token';
let token = '';
function takeToken() {
  const m = location.hash.match(/^#token=([^&]*)&?(.*)$/);
  if (m) {
    token = decodeURIComponent(m[1]);
    try { sessionStorage.setItem(TOKEN_KEY, token); } catch (e) { /* storage disabled: kept in memory */ }
    history.replaceState(null, '', location.pathname + location.search + '#/' + m[2].replace(/^\/+/, ''));
  }
  try { token = sessionStorage.getItem(TOKEN_KEY) || token; } catch (e) { /* storage disabled */ }
}
takeToken();

function askToken() {
  if (document.getElementById('token-form')) return;
  const form = document.createElement('form');
  form.id = 'token-form';
  form.innerHTML = '<label>Access token (http.token_file): <input type="password" id="token-input" ' +
    'autocomplete="off" size="40"></label> <button type="submit">Use</button>';
  form.addEventListener('submit', (ev) => {
    ev.preventDefault();
    token = $('#token-input').value.trim();
    try { sessionStorage.setItem(TOKEN_KEY, token); } catch (e) { /* kept in memory */ }
    form.remove();
    refresh();
  });
  document.body.prepend(form);
}

async function api(path) {
  const headers = token ? { Authorization: `Bearer ${token}` } : {};
  const res = await fetch(path, { cache: 'no-store', headers });
  if (res.status === 401) askToken();
  const body = await res.json();
  if (!res.ok) throw new Error(body.error || `HTTP ${res.status}`);
  return body;
}

function bar(fraction, low) {
  const pct = Math.max(0, Math.min(1, fraction || 0)) * 100;
  return `<span class="bar${low ? ' low' : ''}"><span style="width:${pct.toFixed(0)}%"></span></span>`;
}

function missionLink(m) {
  return `#/mission/${encodeURIComponent(m.vehicle_id)}/${m.mission_id}`;
}

function renderVehicles(data) {
  const rows = data.vehicles.map((v) => {
    const m = v.mission || {};
    const g = v.gantry || {};
    const e = v.estimate || {};
    const link = m.mission_id ? `<a href="${missionLink(m)}">${esc(m.mission_id)}</a>` : '-';
    return `<tr data-vehicle-id="${esc(v.vehicle_id)}" data-phase="${esc(v.phase)}">
      <td>${esc(v.vehicle_id)}</td>
      <td class="${v.online ? 'online' : 'offline'}">${v.online ? 'online' : 'offline'}</td>
      <td>${phase(v.phase)}</td><td>${esc(m.node_id || '-')}</td><td>${link}</td>
      <td class="num">${esc(m.readings ?? '-')}</td><td class="num">${esc(e.iteration ?? '-')}</td>
      <td class="num">${mm(m.estimate_spread_m)}</td>
      <td>${bar((m.energy_delivered_j || 0) / (m.target_energy_j || 1))} ${fix(m.energy_delivered_j, 1)} / ${fix(m.target_energy_j, 0)} J</td>
      <td>${esc(g.phase || '-')} (${fix(g.x_m, 3)}, ${fix(g.y_m, 3)})</td>
      <td class="num">${age(v.age_s)}</td>
      <td class="${m.error_text ? 'error' : ''}">${esc(m.error_text || m.result || '')}</td></tr>`;
  }).join('');
  return `<h2>Vehicles (${data.vehicles.length})</h2><div class="scroll"><table id="vehicles">
    <thead><tr><th>vehicle</th><th>link</th><th>phase</th><th>node</th><th>mission</th><th>readings</th>
    <th>iteration</th><th>spread mm</th><th>energy</th><th>gantry</th><th>heard</th><th>result / error</th></tr></thead>
    <tbody>${rows}</tbody></table></div>`;
}

function renderNodes(data) {
  const rows = data.nodes.map((n) => `<tr data-node-id="${esc(n.node_id)}" data-charge-due="${n.charge_due}">
      <td><a href="#/node/${encodeURIComponent(n.node_id)}">${esc(n.node_id)}</a></td>
      <td>${bar(n.state_of_charge, n.charge_due)} ${fix(n.state_of_charge * 100, 0)} %</td>
      <td class="num">${fix(n.battery_voltage_v, 2)} V</td>
      <td class="num">${age(n.last_charge_age_s)}</td>
      <td class="${n.charge_due ? 'due' : ''}">${n.charge_due ? 'due: ' + esc(n.charge_due_reason) : 'no'}</td>
      <td class="num">${esc(n.records_stored)}</td><td class="num">${esc(n.stored_records)}</td>
      <td class="num">${fix(n.link_rssi_dbm, 0)} dBm</td>
      <td class="${n.online ? 'online' : 'offline'}">${n.has_status ? (n.online ? 'heard' : 'silent') : 'no status'}</td></tr>`).join('');
  return `<h2>Nodes (${data.total}, ${data.charge_due} due for charging)</h2><div class="scroll"><table id="nodes">
    <thead><tr><th>node</th><th>state of charge</th><th>battery</th><th>last charge</th><th>charge due</th>
    <th>records stored</th><th>on node</th><th>RSSI</th><th>link</th></tr></thead><tbody>${rows}</tbody></table></div>`;
}

function missionRows(ms) {
  return ms.map((m) => `<tr data-mission="${esc(m.vehicle_id)}/${esc(m.mission_id)}" data-phase="${esc(m.phase)}">
    <td><a href="${missionLink(m)}">${esc(m.vehicle_id)} / ${esc(m.mission_id)}</a></td><td>${esc(m.node_id)}</td>
    <td>${when(m.started_ns)}</td><td>${phase(m.phase)}</td><td class="num">${esc(m.moves)}</td>
    <td class="num">${esc(m.readings)}</td><td class="num">${mm(m.estimate_spread_m)}</td>
    <td class="num">${fix(m.energy_delivered_j, 1)} J</td><td class="num">${fix(m.efficiency * 100, 0)} %</td>
    <td class="num">${fix(m.duration_s, 1)} s</td><td class="num">${esc(m.records_collected)}</td>
    <td class="${m.error_text ? 'error' : ''}">${esc(m.error_text || m.result)}</td></tr>`).join('');
}

function renderMissions(data) {
  return `<h2>Missions (${data.total} stored, newest first)</h2><div class="scroll"><table id="missions">
    <thead><tr><th>mission</th><th>node</th><th>started</th><th>outcome</th><th>moves</th><th>readings</th>
    <th>error est. mm</th><th>energy</th><th>efficiency</th><th>duration</th><th>records</th><th>result / failure</th></tr></thead>
    <tbody>${missionRows(data.missions)}</tbody></table></div>`;
}

async function fleetView() {
  const [vs, ns, ms] = await Promise.all([api('/api/vehicles'), api('/api/nodes'), api('/api/missions?limit=30')]);
  document.body.dataset.version = vs.version;
  $('#view').innerHTML = renderVehicles(vs) + renderNodes(ns) + renderMissions(ms);
}

// Viridis-like ramp for particle weights (0 = dark purple, 1 = yellow).
function ramp(t) {
  const stops = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];
  const x = Math.max(0, Math.min(1, t)) * (stops.length - 1);
  const i = Math.min(stops.length - 2, Math.floor(x));
  const f = x - i;
  const c = stops[i].map((v, k) => Math.round(v + (stops[i + 1][k] - v) * f));
  return `rgb(${c[0]},${c[1]},${c[2]})`;
}

function workspaceSvg(d) {
  const ws = (d.gantry && d.gantry.workspace_x_m) || 0.8;
  const wsy = (d.gantry && d.gantry.workspace_y_m) || ws;
  const pad = 0.04 * ws;
  let s = `<svg id="workspace" viewBox="${-pad} ${-pad} ${ws + 2 * pad} ${wsy + 2 * pad}" xmlns="http://www.w3.org/2000/svg">`;
  s += `<g transform="translate(0 ${wsy}) scale(1 -1)">`;
  s += `<rect x="0" y="0" width="${ws}" height="${wsy}" fill="#fbfbfd" stroke="#c9d3e0" stroke-width="0.002"/>`;
  for (let g = 0.1; g < ws; g += 0.1) {
    s += `<line x1="${g}" y1="0" x2="${g}" y2="${wsy}" stroke="#eef1f5" stroke-width="0.001"/>`;
    s += `<line x1="0" y1="${g}" x2="${ws}" y2="${g}" stroke="#eef1f5" stroke-width="0.001"/>`;
  }
  const cloud = d.cloud;
  if (cloud && cloud.particles) {
    const ps = cloud.particles.slice().sort((a, b) => a[3] - b[3]);
    const wmax = ps.length ? ps[ps.length - 1][3] || 1 : 1;
    for (const p of ps) {
      // Log scale over three decades: after a reading most weight sits in few particles.
      const t = p[3] > 0 ? 1 + Math.log10(p[3] / wmax) / 3 : 0;
      s += `<circle class="particle" cx="${p[0]}" cy="${p[1]}" r="${0.0035 * ws / 0.8}" fill="${ramp(t)}" fill-opacity="0.8"/>`;
    }
  }
  if (d.path && d.path.length) {
    s += `<polyline class="path" points="${d.path.map((p) => `${p[0]},${p[1]}`).join(' ')}"/>`;
    for (const p of d.path) if (p[2]) s += `<circle class="reading" cx="${p[0]}" cy="${p[1]}" r="0.003"/>`;
  }
  const gx = cloud ? cloud.gantry_x_m : (d.mission ? d.mission.gantry_x_m : null);
  const gy = cloud ? cloud.gantry_y_m : (d.mission ? d.mission.gantry_y_m : null);
  if (gx !== null && gx !== undefined) {
    s += `<rect class="gantry" x="${gx - 0.012}" y="${gy - 0.012}" width="0.024" height="0.024"><title>gantry at this reading</title></rect>`;
  }
  const m = d.mission;
  if (m && (m.estimate_x_m || m.estimate_y_m)) {
    const x = m.estimate_x_m, y = m.estimate_y_m;
    s += `<polygon class="best" points="${x - 0.01},${y - 0.008} ${x + 0.01},${y - 0.008} ${x},${y + 0.012}"><title>estimate</title></polygon>`;
    const r = Math.max(0.004, m.estimate_spread_m || 0);
    s += `<circle class="estimate" cx="${x}" cy="${y}" r="${r}"><title>posterior spread</title></circle>`;
  }
  s += `</g>`;
  s += `<text x="0" y="${wsy + pad * 0.8}">0</text><text x="${ws - 0.03}" y="${wsy + pad * 0.8}">x ${ws} m</text>`;
  s += `<text x="${-pad * 0.9}" y="0.02">y</text></svg>`;
  return s;
}

async function missionView(vehicle, id) {
  const q = selectedIteration === null ? '' : `?iteration=${selectedIteration}`;
  const path = `/api/missions/${encodeURIComponent(vehicle)}/${encodeURIComponent(id)}`;
  let d;
  try {
    d = await api(path + q);
  } catch (err) {
    if (selectedIteration !== null) { selectedIteration = null; d = await api(path); } else throw err;
  }
  const vs = await api(`/api/vehicles/${encodeURIComponent(vehicle)}?limit=1`).catch(() => null);
  if (vs && vs.gantry) d.gantry = vs.gantry;
  document.body.dataset.version = d.version;
  const m = d.mission || {};
  const iters = d.clouds.map((c) => `<button data-iteration="${c.iteration}" class="${d.cloud && d.cloud.iteration === c.iteration ? 'sel' : ''}">${c.iteration}</button>`).join('');
  const e = d.estimate || {};
  $('#view').innerHTML = `<h2>Mission ${esc(vehicle)} / ${esc(id)} ${phase(m.phase || '?')}</h2>
    <div class="grid" id="mission" data-phase="${esc(m.phase)}" data-particles="${d.cloud ? d.cloud.particles.length : 0}" data-path-points="${d.path.length}">
    <div>${workspaceSvg(d)}
      <div class="iters">Particle cloud of iteration: ${iters || '<span class="muted">none yet</span>'}
      ${d.cloud ? `<span class="muted">(showing ${d.cloud.iteration}, ${d.cloud.particle_count} particles)</span>` : ''}</div>
      <p class="muted">Particles coloured by weight, log scale over three decades (dark = low, yellow = high). Line: gantry path, dots: readings;
      cyan square: gantry at that reading; black triangle and red circle: estimate and its spread.</p></div>
    <dl class="kv">
      <dt>vehicle</dt><dd>${esc(m.vehicle_id)}</dd><dt>node</dt><dd>${esc(m.node_id)}</dd>
      <dt>outcome</dt><dd>${phase(m.phase || '?')} ${esc(m.result || '')}</dd>
      <dt>failure</dt><dd class="error">${esc(m.error_text || '-')}</dd>
      <dt>started</dt><dd>${when(m.started_ns)}</dd><dt>ended</dt><dd>${when(m.ended_ns)}</dd>
      <dt>duration</dt><dd>${fix(m.duration_s, 1)} s</dd>
      <dt>moves / readings</dt><dd>${esc(m.moves)} / ${esc(m.readings)}</dd>
      <dt>gantry path</dt><dd>${fix(m.path_m, 3)} m (${d.path.length} points kept)</dd>
      <dt>estimate</dt><dd>(${fix(m.estimate_x_m, 4)}, ${fix(m.estimate_y_m, 4)}) m, h ${fix(m.estimate_h_m, 3)} m</dd>
      <dt>final error estimate</dt><dd>${mm(m.estimate_spread_m)} mm (posterior spread)</dd>
      <dt>estimator</dt><dd>iteration ${esc(e.iteration ?? '-')}, ${esc(e.run_state || '-')}, ESS ${fix(e.effective_sample_size, 0)}</dd>
      <dt>energy</dt><dd>${fix(m.energy_delivered_j, 1)} / ${fix(m.target_energy_j, 0)} J</dd>
      <dt>efficiency</dt><dd>${fix((m.efficiency || 0) * 100, 1)} %</dd>
      <dt>records collected</dt><dd>${esc(m.records_collected)}</dd>
    </dl></div>`;
  for (const b of document.querySelectorAll('.iters button')) {
    b.addEventListener('click', () => { selectedIteration = Number(b.dataset.iteration); refresh(); });
  }
}

function batterySvg(points) {
  if (!points.length) return '<p class="muted">no battery history yet</p>';
  const t0 = points[0][0], t1 = points[points.length - 1][0] || t0 + 1;
  const span = Math.max(1, t1 - t0);
  const pts = points.map((p) => `${((p[0] - t0) / span * 100).toFixed(2)},${(40 - p[2] * 40).toFixed(2)}`).join(' ');
  return `<svg id="battery" viewBox="-2 -2 104 44" style="width:100%;max-width:40em;background:#fff;border:1px solid #c9d3e0">
    <polyline points="${pts}" fill="none" stroke="#2a9d8f" stroke-width="0.6"/></svg>
    <p class="muted">State of charge over ${age(span / 1e9)} (${points.length} stored points).</p>`;
}

async function nodeView(id) {
  const n = await api(`/api/nodes/${encodeURIComponent(id)}`);
  document.body.dataset.version = n.version || document.body.dataset.version;
  const soil = n.soil.map((r) => `<tr><td class="num">${r.record_id}</td><td>${when(r.taken_time_ns)}</td>
    <td class="num">${fix(r.volumetric_water_content, 3)}</td><td class="num">${fix(r.soil_temperature_k, 1)}</td>
    <td class="num">${fix(r.bulk_conductivity_s_m, 3)}</td></tr>`).join('');
  $('#view').innerHTML = `<h2>Node ${esc(id)} ${n.charge_due ? '<span class="due">charge due: ' + esc(n.charge_due_reason) + '</span>' : ''}</h2>
    <dl class="kv"><dt>state of charge</dt><dd>${fix(n.state_of_charge * 100, 1)} %, ${fix(n.battery_voltage_v, 2)} V</dd>
    <dt>last charge</dt><dd>${when(n.last_charge_ns)}</dd><dt>records stored</dt><dd>${n.records_stored}</dd></dl>
    ${batterySvg(n.battery_history)}
    <h2>Missions</h2><div class="scroll"><table><tbody>${missionRows(n.missions)}</tbody></table></div>
    <h2>Soil records (newest ${n.soil.length})</h2><div class="scroll"><table id="soil"><thead><tr><th>record</th><th>taken</th>
    <th>VWC m³/m³</th><th>T K</th><th>EC S/m</th></tr></thead><tbody>${soil}</tbody></table></div>`;
}

async function refresh() {
  clearTimeout(timer);
  const parts = location.hash.replace(/^#\/?/, '').split('/').map(decodeURIComponent);
  try {
    if (parts[0] === 'mission' && parts.length >= 3) {
      // #/mission/<vehicle>/<id>/<iteration> opens one stored iteration (e.g. the first, as in Fig. 4b).
      if (parts.length >= 4 && selectedIteration === null && /^\d+$/.test(parts[3])) selectedIteration = Number(parts[3]);
      await missionView(parts[1], parts[2]);
    }
    else if (parts[0] === 'node' && parts.length >= 2) await nodeView(parts[1]);
    else await fleetView();
    polls += 1;
    document.body.dataset.polls = polls;
    // The version seen by the first poll of this page load: a later, larger data-version proves
    // that the page updated itself.
    if (!document.body.dataset.firstVersion) document.body.dataset.firstVersion = document.body.dataset.version;
    $('#updated').textContent = `updated ${new Date().toLocaleTimeString()}`;
  } catch (err) {
    $('#updated').innerHTML = `<span class="error">${esc(err.message)}</span>`;
  }
  timer = setTimeout(refresh, pollPeriodMs);
}

async function summary() {
  try {
    const s = await api('/api/summary');
    pollPeriodMs = Math.max(100, s.poll_period_s * 1000);
    document.title = s.title;
    $('#title').textContent = s.title;
    const phases = Object.entries(s.vehicle_phases).map(([p, n]) => `${n} ${p.toLowerCase()}`).join(', ');
    $('#summary').textContent = `${s.vehicles} vehicles (${phases || 'none'}) · ${s.nodes} nodes, ` +
      `${s.nodes_charge_due} due · ${s.missions_stored} missions · ${s.soil_records_stored} soil records`;
  } catch (err) {
    $('#summary').textContent = 'monitor unreachable';
  }
  setTimeout(summary, 2000);
}

window.addEventListener('hashchange', () => { selectedIteration = null; refresh(); });
summary().then(refresh);
