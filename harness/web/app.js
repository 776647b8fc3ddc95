// gist serve's page: search, results, the route on the store map, the
// directions step by step, speech. Vanilla JavaScript, no build step.
'use strict';

const $ = (id) => document.getElementById(id);
const SVG_NS = 'http://www.w3.org/2000/svg';
const CLASS_WORDS = {
  exact: 'Exact match',
  alternative: 'Alternative',
  related: 'Related',
};

let mapInfo = null;
let steps = [];
let currentStep = -1;
let lastAnswer = null;

// Live regions exist from the start; clearing first makes a screen reader
// announce a repeated message again.
function announce(id, text) {
  const region = $(id);
  region.textContent = '';
  window.setTimeout(() => { region.textContent = text; }, 50);
}

function el(tag, attrs, text) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
  if (text !== undefined) e.textContent = text;
  return e;
}

function svg(tag, attrs) {
  const e = document.createElementNS(SVG_NS, tag);
  for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, String(v));
  return e;
}

async function getJson(url, options) {
  const res = await fetch(url, options);
  let body = null;
  try { body = await res.json(); } catch (e) { body = null; }
  if (!res.ok) {
    const message = body && body.error ? body.error : `HTTP ${res.status}`;
    const err = new Error(message);
    err.status = res.status;
    throw err;
  }
  return body;
}

function metres(m) {
  const r = Math.max(1, Math.round(m));
  return r === 1 ? 'about 1 metre' : `about ${r} metres`;
}

// Map frame metres → pixels of /map.png (top row first).
function toPixel(p) {
  const col = (p[0] - mapInfo.origin_m[0]) / mapInfo.resolution_m;
  const row = mapInfo.height - (p[1] - mapInfo.origin_m[1]) / mapInfo.resolution_m;
  return [col, row];
}

function drawMap(paths, stops, description) {
  const map = $('map');
  for (const node of Array.from(map.childNodes)) {
    if (node.nodeName !== 'title' && node.nodeName !== 'desc') map.removeChild(node);
  }
  $('map-desc').textContent = description;
  if (!mapInfo) return;
  const w = mapInfo.width, h = mapInfo.height;
  map.setAttribute('viewBox', `0 0 ${w} ${h}`);
  map.appendChild(svg('image', { href: '/map.png', x: 0, y: 0, width: w, height: h }));
  const scale = Math.max(w, h) / 400;
  for (const path of paths) {
    if (path.length < 2) continue;
    const points = path.map((p) => toPixel(p).map((v) => v.toFixed(1)).join(',')).join(' ');
    // A white halo under a dark dashed line: visible on any cell colour.
    map.appendChild(svg('polyline', {
      points, fill: 'none', stroke: '#ffffff', 'stroke-width': 7 * scale,
      'stroke-linejoin': 'round', 'stroke-linecap': 'round',
    }));
    map.appendChild(svg('polyline', {
      points, fill: 'none', stroke: '#0b4f9c', 'stroke-width': 4 * scale,
      'stroke-dasharray': `${8 * scale} ${4 * scale}`,
      'stroke-linejoin': 'round', 'stroke-linecap': 'round', class: 'route-line',
    }));
  }
  const marker = (p, label) => {
    const [x, y] = toPixel(p);
    map.appendChild(svg('circle', {
      cx: x, cy: y, r: 9 * scale, fill: '#ffffff', stroke: '#1a1a1a', 'stroke-width': 2 * scale,
    }));
    const t = svg('text', {
      x, y: y + 4 * scale, 'text-anchor': 'middle', 'font-size': 12 * scale,
      'font-weight': 700, fill: '#1a1a1a',
    });
    t.textContent = label;
    map.appendChild(t);
  };
  if (paths.length && paths[0].length) marker(paths[0][0], 'S');
  stops.forEach((p, i) => marker(p, String(i + 1)));
}

function showSteps(list) {
  steps = list;
  const ol = $('steps');
  ol.replaceChildren();
  list.forEach((s, i) => ol.appendChild(el('li', { id: `step-${i}` }, s)));
  currentStep = list.length ? 0 : -1;
  markStep(false);
}

function markStep(speakIt) {
  const items = $('steps').children;
  for (let i = 0; i < items.length; ++i) {
    if (i === currentStep) items[i].setAttribute('aria-current', 'step');
    else items[i].removeAttribute('aria-current');
  }
  $('prev').disabled = currentStep <= 0;
  $('next').disabled = currentStep < 0 || currentStep >= steps.length - 1;
  $('repeat').disabled = currentStep < 0;
  $('speak').disabled = currentStep < 0 || !('speechSynthesis' in window);
  $('stop-speaking').disabled = !('speechSynthesis' in window);
  if (currentStep >= 0) {
    announce('step-status', `Step ${currentStep + 1} of ${steps.length}: ${steps[currentStep]}`);
    if (speakIt) speak(steps[currentStep]);
  }
}

function speak(text) {
  if (!('speechSynthesis' in window)) return;
  window.speechSynthesis.cancel();
  const u = new SpeechSynthesisUtterance(text);
  u.lang = document.documentElement.lang || 'en';
  window.speechSynthesis.speak(u);
}

async function routeTo(name, label, from) {
  const params = new URLSearchParams({ to: name });
  if (from) params.set('from', `${from[0]},${from[1]}`);
  announce('route-status', `Finding the way to ${label}…`);
  $('route-section').hidden = false;
  try {
    const r = await getJson(`/api/route?${params}`);
    const route = r.route;
    if (route.status !== 'ok') {
      showSteps([]);
      drawMap([], [], `No route to ${label}: ${route.message}.`);
      announce('route-status', `No route to ${label}: ${route.message}.`);
      return;
    }
    const target = r.target.zone_estimate
      ? `the ${r.target.zone || 'zone'} area (where ${label} should be)`
      : r.target.name;
    drawMap([route.path_m], [route.goal_m],
      `Route of ${metres(route.length_m)} with ${route.turn_count} turns from the start (S) to ${target} (1). The directions are listed below.`);
    showSteps(r.steps);
    $('route-heading').textContent = `Route to ${label}`;
    announce('route-status',
      `Route ready to ${target}: ${r.steps.length} steps, ${metres(route.length_m)}.`);
    $('route-heading').focus();
  } catch (e) {
    showSteps([]);
    drawMap([], [], 'No route.');
    announce('route-status', `No route to ${label}: ${e.message}`);
  }
}

function hitItem(hit) {
  const li = el('li');
  const line = el('p', { class: 'hit-line' });
  line.appendChild(el('span', { class: 'hit-name' }, hit.name));
  line.appendChild(el('span', { class: `badge badge-${hit.class}` }, CLASS_WORDS[hit.class] || hit.class));
  li.appendChild(line);
  let why = hit.reason;
  if (hit.ingredient) why += ` — for ${hit.ingredient}`;
  if (hit.zone) why += `; aisle area: ${(mapInfo && mapInfo.zones[hit.zone]) || hit.zone}`;
  li.appendChild(el('p', { class: 'reason' }, why));
  const b = el('button', { type: 'button', class: 'route-button' }, `Route to ${hit.name}`);
  b.addEventListener('click', () => routeTo(hit.name, hit.name));
  li.appendChild(b);
  return li;
}

function showAnswer(a, query) {
  lastAnswer = a;
  $('results-section').hidden = false;
  $('answer-message').textContent = a.message;
  const notes = $('answer-notes');
  notes.replaceChildren();
  for (const n of a.notes || []) notes.appendChild(el('li', {}, n));
  for (const t of a.targets || []) {
    if (t.kind !== 'product') notes.appendChild(el('li', {}, `${t.label}: ${t.reason}`));
  }

  const list = $('results-list');
  list.replaceChildren();
  for (const h of a.hits) list.appendChild(hitItem(h));
  $('hits-heading').hidden = a.hits.length === 0;

  // Several targets (a dish): the walk through them, in order.
  const stopsBox = $('stops');
  const stops = $('stops-list');
  stops.replaceChildren();
  const plan = a.route;
  const routed = (a.targets || []).filter((t) => t.kind !== 'none');
  if (a.intent === 'dish' && plan && plan.target_order && plan.target_order.length) {
    stopsBox.hidden = false;
    plan.target_order.forEach((ti, k) => {
      const t = a.targets[ti];
      const leg = plan.legs[k];
      const what = t.kind === 'product' ? a.hits[t.hit].name : `the ${t.zone_name || 'zone'} area`;
      const li = el('li');
      li.appendChild(el('p', { class: 'hit-name' }, `${t.label}: ${what}`));
      li.appendChild(el('p', { class: 'reason' }, `${t.reason}; ${metres(leg.length_m)} from the ${k ? 'previous stop' : 'start'}`));
      const from = k > 0 ? plan.legs[k - 1].path_m.slice(-1)[0] : null;
      const name = t.kind === 'product' ? a.hits[t.hit].name : t.label;
      const b = el('button', { type: 'button', class: 'route-button' }, `Directions to ${t.label}`);
      b.addEventListener('click', () => routeTo(name, t.label, from));
      li.appendChild(b);
      stops.appendChild(li);
    });
    for (const u of plan.unreachable || []) {
      stops.appendChild(el('li', {}, `${a.targets[u].label}: no walking route reaches it`));
    }
    $('route-section').hidden = false;
    drawMap(plan.legs.map((l) => l.path_m),
      plan.target_order.map((ti) => a.targets[ti].position_m),
      `Walk of ${metres(plan.length_m)} from the start (S) through ${plan.target_order.length} stops, numbered in walking order; the shopping list names them.`);
    showSteps([]);
    $('route-heading').textContent = 'Route through the shopping list';
    announce('route-status', `Shopping route ready: ${plan.target_order.length} stops, ${metres(plan.length_m)}. Choose a stop for directions.`);
  } else {
    stopsBox.hidden = true;
  }

  const n = a.hits.length;
  let summary = `${n} ${n === 1 ? 'result' : 'results'} for “${query}”.`;
  if (a.status === 'zone_estimate') summary += ' Not mapped exactly: the likely area is shown.';
  if (a.status === 'not_found') summary += ' Nothing found, not even its area.';
  if (a.status === 'partial') summary += ' Some ingredients were not found.';
  if (a.intent === 'dish' && routed.length) summary += ` Shopping list of ${routed.length} stops.`;
  announce('search-status', summary);
  // A zone estimate with no product hit: its route straight away.
  if (n === 0 && routed.length === 1 && a.intent !== 'dish') {
    routeTo(routed[0].label, routed[0].label);
  }
}

async function onSearch(ev) {
  ev.preventDefault();
  const q = $('q').value.trim();
  $('search-error').textContent = '';
  if (!q) {
    $('search-error').textContent = 'Type what you are looking for first.';
    $('q').focus();
    return;
  }
  announce('search-status', `Searching for “${q}”…`);
  try {
    const a = await getJson(`/api/search?${new URLSearchParams({ q })}`);
    showAnswer(a, q);
  } catch (e) {
    $('search-status').textContent = '';
    $('search-error').textContent = `Search failed: ${e.message}`;
  }
}

async function onLocate(ev) {
  ev.preventDefault();
  const file = $('photo').files[0];
  if (!file) {
    announce('locate-status', 'Choose a photo first.');
    return;
  }
  announce('locate-status', 'Locating…');
  try {
    const r = await getJson('/api/localize', {
      method: 'POST', headers: { 'Content-Type': file.type || 'image/jpeg' }, body: file,
    });
    const best = r.hypotheses[0];
    announce('locate-status',
      `You are probably at (${best.x_m.toFixed(1)}, ${best.y_m.toFixed(1)}) m${best.zone ? `, in ${best.zone}` : ''}.`);
  } catch (e) {
    announce('locate-status', `Could not locate you: ${e.message}`);
  }
}

async function init() {
  $('search-form').addEventListener('submit', onSearch);
  $('locate-form').addEventListener('submit', onLocate);
  $('prev').addEventListener('click', () => { if (currentStep > 0) { --currentStep; markStep($('auto-speak').checked); } });
  $('next').addEventListener('click', () => { if (currentStep < steps.length - 1) { ++currentStep; markStep($('auto-speak').checked); } });
  $('repeat').addEventListener('click', () => markStep($('auto-speak').checked));
  $('speak').addEventListener('click', () => { if (currentStep >= 0) speak(steps[currentStep]); });
  $('stop-speaking').addEventListener('click', () => { if ('speechSynthesis' in window) window.speechSynthesis.cancel(); });
  const auto = $('auto-speak');
  auto.checked = window.localStorage.getItem('gist-auto-speak') === '1';
  auto.addEventListener('change', () => window.localStorage.setItem('gist-auto-speak', auto.checked ? '1' : '0'));
  markStep(false);
  try {
    mapInfo = await getJson('/api/map');
    const size = `${(mapInfo.width * mapInfo.resolution_m).toFixed(0)} × ${(mapInfo.height * mapInfo.resolution_m).toFixed(0)} m`;
    $('map-summary').textContent = mapInfo.has_products
      ? `Store map of ${size} with ${mapInfo.products} mapped products. Routes start at ${mapInfo.start.source.replace(/ \(.*\)$/, '')}.`
      : `Store map of ${size}, geometry only: searches give the likely area at best.`;
  } catch (e) {
    $('map-summary').textContent = `The store map did not load: ${e.message}`;
  }
}

document.addEventListener('DOMContentLoaded', init);
