// report.js: draws a `strata report` page from the JSON blob in #report-data (the model is
// described in report_data.h). strata-report compiles this file in and inlines it before
// Chart.js, so that its first lines, the error hooks, run before anything else.
//
// The page: header; table of runs (click a header to sort; again to reverse); charts; map
// pictures; trajectories over maps. Opened as report.html#selftest, once everything is drawn it
// checks itself and writes a JSON verdict into <pre id="selftest">:
//   {ok, errors: [...], charts: [{title, ink, points, drawn}],
//    table: {column, rows, ascending, descending, failed: [{point, error}]},
//    pictures: {count, loaded}, overlays: [{map, drawn, ink, trajectory_pixels}]}
// ok is true when no error was recorded, every chart has ink on its canvas and data points, the
// table sorted by a numeric column reads ascending then descending, every picture decoded and
// every overlay drew its map and its trajectories (pixels of the trajectories' colours).
'use strict';

// First thing: every uncaught error, rejected promise and console.error is kept for the verdict.
const strataErrors = [];
window.onerror = (message, source, line, column) => {
  strataErrors.push(`${message} (${source}:${line}:${column})`);
};
window.addEventListener('unhandledrejection', (event) => {
  const reason = event.reason;
  strataErrors.push(`unhandled rejection: ${reason && reason.message ? reason.message : reason}`);
});
(() => {
  const original = console.error;
  console.error = function (...args) {
    strataErrors.push(args.map(String).join(' '));
    return original.apply(console, args);
  };
})();

const StrataReport = (() => {
  // Tableau 10: distinct in print and for most colour vision.
  const kPalette = ['#4e79a7', '#f28e2b', '#59a14f', '#e15759', '#76b7b2', '#edc948', '#b07aa1',
    '#ff9da7', '#9c755f', '#bab0ac'];
  // Trajectory colours, none of them a colour of a map render (white, greys, green).
  const kTrajectoryColours = [[255, 45, 85], [0, 122, 255], [255, 149, 0], [175, 82, 222],
    [0, 199, 190]];

  // --- Small helpers ----------------------------------------------------------------------

  function el(tag, attrs, ...children) {
    const node = document.createElement(tag);
    for (const [key, value] of Object.entries(attrs || {})) {
      if (value === null || value === undefined || value === false) continue;
      if (key === 'class') node.className = value;
      else if (key === 'text') node.textContent = value;
      else node.setAttribute(key, value === true ? '' : value);
    }
    for (const child of children) {
      if (child === null || child === undefined) continue;
      node.append(child instanceof Node ? child : document.createTextNode(String(child)));
    }
    return node;
  }

  function isMissing(v) {
    return v === null || v === undefined || v === '' || (typeof v === 'number' && !isFinite(v));
  }

  // Numbers as a table shows them; the exact value is in the cell's title.
  function fmt(v) {
    if (isMissing(v)) return '';
    if (typeof v !== 'number') return String(v);
    if (Number.isInteger(v)) return String(v);
    const a = Math.abs(v);
    if (a >= 1000) return v.toFixed(0);
    if (a >= 100) return v.toFixed(1);
    if (a >= 0.001) return String(+v.toPrecision(4));
    return v.toExponential(2);
  }

  function failed(run) {
    return run.exit_code !== 0;
  }

  function describeRun(run) {
    const parts = [];
    if (run.dataset) parts.push(run.dataset);
    if (run.seed !== null) parts.push(`seed ${run.seed}`);
    return parts.length ? `${run.point} (${parts.join(', ')})` : run.point;
  }

  function rgb(c) {
    return `rgb(${c[0]}, ${c[1]}, ${c[2]})`;
  }

  // --- Header -----------------------------------------------------------------------------

  function renderHeader(data) {
    const runs = data.runs.length;
    const failures = data.runs.filter(failed).length;
    const facts = [
      data.kind === 'sweep' ? 'sweep' : 'run',
      `${runs} run${runs === 1 ? '' : 's'}`,
      `${failures} failed`,
      data.versions.length ? `strata ${data.versions.join(', ')}` : 'strata version unknown',
    ];
    const header = el('header', {},
      el('h1', {text: data.title || '(untitled)'}),
      el('p', {class: 'facts'}, facts.join(' \u00b7 ')));
    const details = el('dl', {class: 'details'});
    const add = (term, value) => {
      if (isMissing(value) || (Array.isArray(value) && !value.length)) return;
      details.append(el('dt', {text: term}), el('dd', {text: value}));
    };
    add(data.kind === 'sweep' ? 'sweep file' : 'pipeline file', data.file);
    add('overrides', data.overrides.join(' '));
    add('axes', data.axes.map((a) => `${a.name} (${a.variants.join(', ')})`).join('; '));
    add('datasets', data.datasets.filter((d) => d !== '').join(', '));
    header.append(details);
    const nav = el('nav', {});
    for (const [id, label] of [['runs', 'runs'], ['charts', 'charts'], ['pictures', 'maps'],
      ['trajectories', 'trajectories']]) {
      nav.append(el('a', {href: `#${id}`, text: label}));
    }
    header.append(nav);
    return header;
  }

  function renderNotes(data) {
    if (!data.notes.length) return null;
    const list = el('ul', {class: 'notes'});
    for (const note of data.notes) list.append(el('li', {text: note}));
    return el('section', {id: 'notes'}, el('h2', {text: 'Notes'}), list);
  }

  // --- Table ------------------------------------------------------------------------------

  function tableColumns(data) {
    const columns = [
      {id: 'point', label: data.kind === 'sweep' ? 'point' : 'pipeline', value: (r) => r.point},
      {id: 'dataset', label: 'dataset', value: (r) => r.dataset},
      {id: 'seed', label: 'seed', value: (r) => r.seed},
      {id: 'status', label: 'exit / error', value: (r) => r.exit_code, status: true},
      {id: 'wall_seconds', label: 'wall s', value: (r) => r.wall_seconds},
      {id: 'peak_rss_mb', label: 'peak MB', value: (r) => r.peak_rss_mb},
    ];
    for (const m of data.metrics) {
      columns.push({id: `metric:${m}`, label: m, value: (r) => r.metrics[m], group: 'metric'});
    }
    for (const c of data.counters) {
      columns.push({id: `counter:${c}`, label: c, value: (r) => r.counters[c], group: 'secondary'});
    }
    for (const b of data.busy) {
      columns.push({id: `busy:${b}`, label: `${b} busy s`, value: (r) => r.busy[b],
        group: 'secondary'});
    }
    // A run folder has no dataset or seed: no empty columns for them.
    const shown = columns.filter((c) => c.status || c.group ||
      data.runs.some((r) => !isMissing(c.value(r))));
    for (const c of shown) {
      const values = data.runs.map(c.value).filter((v) => !isMissing(v));
      c.numeric = values.length > 0 && values.every((v) => typeof v === 'number');
    }
    return shown;
  }

  function statusCell(run) {
    const td = el('td', {class: 'status'});
    if (run.exit_code === null) td.append(el('span', {class: 'code', text: 'exit ?'}));
    else td.append(el('span', {class: 'code', text: `exit ${run.exit_code}`}));
    if (run.partial) td.append(' ', el('span', {class: 'partial', text: 'partial'}));
    if (run.error) td.append(el('div', {class: 'error', text: run.error}));
    return td;
  }

  function renderTable(data, report) {
    const columns = tableColumns(data);
    const secondary = columns.filter((c) => c.group === 'secondary').length;
    const table = el('table', {id: 'runs-table'});
    const headRow = el('tr', {});
    columns.forEach((c, i) => {
      const th = el('th', {class: [c.group, c.numeric ? 'num' : 'str'].filter(Boolean).join(' '),
        'data-col': c.id, tabindex: 0, 'aria-sort': 'none', title: `sort by ${c.label}`},
      c.label);
      th.addEventListener('click', () => sortBy(i));
      th.addEventListener('keydown', (e) => {
        if (e.key === 'Enter' || e.key === ' ') {
          e.preventDefault();
          sortBy(i);
        }
      });
      headRow.append(th);
    });
    table.append(el('thead', {}, headRow));
    const tbody = el('tbody', {});
    const rows = data.runs.map((run, index) => {
      const tr = el('tr', {class: failed(run) ? 'failed' : null, 'data-run': index,
        title: run.run_dir ? `run folder ${run.run_dir}` : null});
      for (const c of columns) {
        const v = c.value(run);
        let td;
        if (c.status) {
          td = statusCell(run);
        } else {
          td = el('td', {class: [c.group, c.numeric ? 'num' : 'str'].filter(Boolean).join(' '),
            title: typeof v === 'number' && !Number.isInteger(v) ? String(v) : null},
          c.numeric ? fmt(v) : (isMissing(v) ? '' : String(v)));
        }
        if (!isMissing(v)) td.dataset.value = String(v);
        tr.append(td);
      }
      tbody.append(tr);
      return {tr, run, index};
    });
    table.append(tbody);

    const state = {column: -1, direction: 1};
    function sortBy(i) {
      const c = columns[i];
      state.direction = state.column === i ? -state.direction : 1;
      state.column = i;
      const d = state.direction;
      rows.sort((a, b) => {
        const va = c.value(a.run);
        const vb = c.value(b.run);
        // Missing values stay at the bottom whichever the direction.
        const ma = isMissing(va);
        const mb = isMissing(vb);
        if (ma || mb) return ma === mb ? a.index - b.index : (ma ? 1 : -1);
        const order = c.numeric ? va - vb : String(va).localeCompare(String(vb));
        return order !== 0 ? d * order : a.index - b.index;
      });
      for (const r of rows) tbody.append(r.tr);
      headRow.querySelectorAll('th').forEach((th, j) => {
        th.setAttribute('aria-sort', j !== i ? 'none' : (d > 0 ? 'ascending' : 'descending'));
      });
    }

    const section = el('section', {id: 'runs'}, el('h2', {text: 'Runs'}));
    if (secondary) {
      const box = el('input', {type: 'checkbox', id: 'show-secondary'});
      box.addEventListener('change', () => table.classList.toggle('show-secondary', box.checked));
      section.append(el('p', {class: 'controls'}, box,
        el('label', {for: 'show-secondary',
          text: ` show counters and busy times (${secondary} columns)`})));
    }
    section.append(el('p', {class: 'caption', text: 'Click a column header to sort by it, again ' +
      'to reverse; empty cells stay at the bottom. Failed runs are tinted, their error shown.'}));
    section.append(el('div', {class: 'table-wrap'}, table));
    report.table = {table, columns, tbody};
    return section;
  }

  // --- Charts -----------------------------------------------------------------------------

  // Whiskers from each bar's dataset.spread[i] = {min, max}: the spread the bar's mean hides.
  const errorBars = {
    id: 'strataErrorBars',
    afterDatasetsDraw(chart) {
      const ctx = chart.ctx;
      const y = chart.scales.y;
      chart.data.datasets.forEach((dataset, i) => {
        if (!dataset.spread || !chart.isDatasetVisible(i)) return;
        chart.getDatasetMeta(i).data.forEach((bar, j) => {
          const s = dataset.spread[j];
          if (!s || s.n < 2) return;
          const top = y.getPixelForValue(s.max);
          const bottom = y.getPixelForValue(s.min);
          const half = Math.max(3, Math.min(10, (bar.width || 12) / 4));
          ctx.save();
          ctx.strokeStyle = '#222';
          ctx.lineWidth = 1.5;
          ctx.beginPath();
          ctx.moveTo(bar.x, top);
          ctx.lineTo(bar.x, bottom);
          ctx.moveTo(bar.x - half, top);
          ctx.lineTo(bar.x + half, top);
          ctx.moveTo(bar.x - half, bottom);
          ctx.lineTo(bar.x + half, bottom);
          ctx.stroke();
          ctx.restore();
        });
      });
    },
  };

  function stats(values) {
    if (!values.length) return {n: 0, mean: null, min: null, max: null};
    const sum = values.reduce((a, b) => a + b, 0);
    return {n: values.length, mean: sum / values.length, min: Math.min(...values),
      max: Math.max(...values)};
  }

  function chartCard(report, title, height, caption, config) {
    const canvas = el('canvas', {role: 'img', 'aria-label': title});
    const box = el('div', {class: 'chart-box', style: `height: ${height}px`}, canvas);
    const card = el('figure', {class: 'chart'}, el('h4', {text: title}), box,
      el('figcaption', {text: caption}));
    report.pendingCharts.push({canvas, title, config});
    return card;
  }

  function axisChart(data, report, axis, metric) {
    const others = data.axes.filter((a) => a !== axis).map((a) => a.name);
    const datasets = data.datasets.length ? data.datasets : [''];
    const ok = data.runs.filter((r) => !failed(r) && typeof r.metrics[metric] === 'number');
    const series = datasets.map((d, i) => {
      const spread = axis.variants.map((v) => stats(ok.filter((r) => r.dataset === d &&
        (axis.all || r.variants[axis.name] === v)).map((r) => r.metrics[metric])));
      return {
        label: d || '(no dataset)',
        data: spread.map((s) => s.mean),
        spread,
        backgroundColor: `${kPalette[i % kPalette.length]}cc`,
        borderColor: kPalette[i % kPalette.length],
        borderWidth: 1,
      };
    });
    const all = series.flatMap((s) => s.spread).filter((s) => s.n > 0);
    const low = Math.min(0, ...all.map((s) => s.min));
    const high = Math.max(0, ...all.map((s) => s.max));
    const held = axis.all ? 'all runs' : (others.length ?
      `a marginal mean over the seeds and every variant of ${others.join(', ')}` :
      'a mean over the seeds');
    const caption = `Bars: mean of ${metric} over the successful runs ` +
      (axis.all ? '' : `with each variant of ${axis.name} `) + `(${held}), one series per ` +
      'dataset. Whiskers: min\u2013max of those runs (drawn for 2 runs or more; hover a bar ' +
      'for n). Failed runs and runs without this metric are left out.';
    return chartCard(report, metric, 280, caption, {
      type: 'bar',
      data: {labels: axis.variants, datasets: series},
      options: {
        animation: false,
        responsive: true,
        maintainAspectRatio: false,
        plugins: {
          legend: {position: 'bottom'},
          tooltip: {callbacks: {label: (ctx) => {
            const s = ctx.dataset.spread[ctx.dataIndex];
            return s.n ? `${ctx.dataset.label}: mean ${fmt(s.mean)}, min ${fmt(s.min)}, ` +
              `max ${fmt(s.max)}, n ${s.n}` : `${ctx.dataset.label}: no runs`;
          }}},
        },
        scales: {
          x: {title: {display: true, text: axis.all ? '' : axis.name}},
          y: {beginAtZero: true, suggestedMin: low, suggestedMax: high,
            title: {display: true, text: metric}},
        },
      },
      plugins: [errorBars],
    });
  }

  function runChart(data, report) {
    const run = data.runs[0];
    // Metrics in metres, degrees and counts side by side: a logarithmic axis keeps each
    // readable; zeros (which it cannot draw) stay in the table only.
    const names = data.metrics.filter((m) => typeof run.metrics[m] === 'number' &&
      run.metrics[m] > 0);
    const caption = 'The run\u2019s headline metrics (metrics.json, "metrics") above zero, each ' +
      'in its own unit, on a logarithmic axis; the table has them all.';
    return chartCard(report, 'metrics', 60 + 32 * names.length, caption, {
      type: 'bar',
      data: {labels: names, datasets: [{label: run.point, data: names.map((m) => run.metrics[m]),
        backgroundColor: `${kPalette[0]}cc`, borderColor: kPalette[0], borderWidth: 1}]},
      options: {
        indexAxis: 'y',
        animation: false,
        responsive: true,
        maintainAspectRatio: false,
        plugins: {legend: {display: false}},
        scales: {x: {type: 'logarithmic'}},
      },
    });
  }

  function renderCharts(data, report) {
    const section = el('section', {id: 'charts'}, el('h2', {text: 'Charts'}));
    if (!data.metrics.length) {
      section.append(el('p', {class: 'caption', text: 'No run reported a headline metric.'}));
      return section;
    }
    if (data.kind === 'run') {
      section.append(el('div', {class: 'chart-grid'}, runChart(data, report)));
      return section;
    }
    // A sweep over datasets alone has no axis: one bar per dataset over every run.
    const axes = data.axes.length ? data.axes : [{name: '', variants: ['all runs'], all: true}];
    for (const axis of axes) {
      if (!axis.all) section.append(el('h3', {text: `by ${axis.name}`}));
      const grid = el('div', {class: 'chart-grid'});
      for (const metric of data.metrics) grid.append(axisChart(data, report, axis, metric));
      section.append(grid);
    }
    return section;
  }

  function drawCharts(report) {
    if (typeof Chart === 'undefined') {
      console.error('strata report: Chart.js did not load; no chart is drawn');
      return;
    }
    for (const pending of report.pendingCharts) {
      const chart = new Chart(pending.canvas, pending.config);
      report.charts.push({canvas: pending.canvas, title: pending.title, chart});
    }
  }

  // --- Pictures and trajectories ----------------------------------------------------------

  function loadImage(img, uri, what) {
    return new Promise((resolve) => {
      img.onload = () => resolve(true);
      img.onerror = () => {
        console.error(`strata report: the image ${what} did not decode`);
        resolve(false);
      };
      img.src = uri;
    });
  }

  function renderPictures(data, report) {
    const section = el('section', {id: 'pictures'}, el('h2', {text: 'Maps'}),
      el('p', {class: 'caption', text: data.picture_rule}));
    const grid = el('div', {class: 'picture-grid'});
    for (const picture of data.pictures) {
      const run = data.runs[picture.run];
      const img = el('img', {alt: picture.file});
      report.loads.push(loadImage(img, picture.uri, picture.file));
      report.images.push(img);
      grid.append(el('figure', {class: 'picture'}, img,
        el('figcaption', {}, el('strong', {text: picture.file}), ` \u2014 ${describeRun(run)}`)));
    }
    if (!data.pictures.length) section.append(el('p', {text: 'No PNG in the pictured runs.'}));
    section.append(grid);
    return section;
  }

  // World (x, y) to canvas pixels: into the map's frame (its origin and yaw), then cells; image
  // row 0 is the map's top (largest y), as map_server has it (REP 103: x right, y up).
  function toCanvas(overlay, scale, x, y) {
    const [ox, oy, yaw] = overlay.origin;
    const c = Math.cos(yaw);
    const s = Math.sin(yaw);
    const dx = x - ox;
    const dy = y - oy;
    const mx = c * dx + s * dy;
    const my = -s * dx + c * dy;
    return [mx / overlay.resolution * scale, (overlay.height - my / overlay.resolution) * scale];
  }

  function drawOverlay(overlay, img, canvas, scale) {
    const ctx = canvas.getContext('2d');
    ctx.imageSmoothingEnabled = false;
    ctx.drawImage(img, 0, 0, canvas.width, canvas.height);
    const width = Math.max(2, Math.round(Math.max(canvas.width, canvas.height) / 250));
    overlay.trajectories.forEach((trajectory, i) => {
      const colour = rgb(kTrajectoryColours[i % kTrajectoryColours.length]);
      const points = trajectory.points.map(([x, y]) => toCanvas(overlay, scale, x, y));
      if (!points.length) return;
      ctx.save();
      ctx.strokeStyle = colour;
      ctx.fillStyle = colour;
      ctx.lineWidth = width;
      ctx.lineJoin = 'round';
      ctx.lineCap = 'round';
      ctx.beginPath();
      ctx.moveTo(...points[0]);
      for (const p of points.slice(1)) ctx.lineTo(...p);
      ctx.stroke();
      // Start: a disc; end: a square.
      ctx.beginPath();
      ctx.arc(points[0][0], points[0][1], width * 2.5, 0, 2 * Math.PI);
      ctx.fill();
      const end = points[points.length - 1];
      ctx.fillRect(end[0] - width * 2, end[1] - width * 2, width * 4, width * 4);
      ctx.restore();
    });
    canvas.dataset.drawn = '1';
  }

  function renderOverlays(data, report) {
    const section = el('section', {id: 'trajectories'}, el('h2', {text: 'Trajectories'}));
    if (!data.overlays.length) {
      section.append(el('p', {class: 'caption', text: 'No pictured run has both a TUM ' +
        'trajectory (*.tum) and a map_server map (YAML with its image).'}));
      return section;
    }
    section.append(el('p', {class: 'caption', text: 'Each trajectory (TUM, x and y) drawn over ' +
      'the map through the map YAML\u2019s resolution and origin; x right, y up. A disc marks ' +
      'the start, a square the end.'}));
    const grid = el('div', {class: 'picture-grid'});
    for (const overlay of data.overlays) {
      const run = data.runs[overlay.run];
      // Small maps are drawn larger, so that a line of a few pixels stays thin beside a cell.
      const longSide = Math.max(overlay.width, overlay.height);
      const scale = Math.min(4096 / longSide, Math.max(1, 800 / longSide));
      const canvas = el('canvas', {class: 'overlay', width: Math.round(overlay.width * scale),
        height: Math.round(overlay.height * scale), role: 'img',
        'aria-label': `trajectories over ${overlay.map}`});
      const legend = el('span', {class: 'legend'});
      overlay.trajectories.forEach((t, i) => {
        const colour = rgb(kTrajectoryColours[i % kTrajectoryColours.length]);
        legend.append(el('span', {class: 'swatch', style: `background: ${colour}`}), ` ${t.file} `);
      });
      grid.append(el('figure', {class: 'picture'}, canvas, el('figcaption', {},
        el('strong', {text: overlay.map}), ` \u2014 ${describeRun(run)}`, el('br'), legend)));
      const img = new Image();
      const uri = overlay.uri || data.pictures[overlay.picture].uri;
      report.loads.push(loadImage(img, uri, overlay.map).then((ok) => {
        if (ok) drawOverlay(overlay, img, canvas, scale);
      }));
      report.overlays.push({overlay, canvas});
    }
    section.append(grid);
    return section;
  }

  // --- Self-test --------------------------------------------------------------------------

  // The canvas's RGBA bytes, read once per canvas (each readback is slow).
  function pixels(canvas) {
    if (!canvas.width || !canvas.height) return new Uint8ClampedArray(0);
    return canvas.getContext('2d').getImageData(0, 0, canvas.width, canvas.height).data;
  }

  function inkOf(p) {
    let ink = 0;
    for (let i = 3; i < p.length; i += 4) if (p[i] > 0) ++ink;
    return ink;
  }

  function colourPixels(p, colour) {
    let n = 0;
    for (let i = 0; i < p.length; i += 4) {
      if (Math.abs(p[i] - colour[0]) < 24 && Math.abs(p[i + 1] - colour[1]) < 24 &&
          Math.abs(p[i + 2] - colour[2]) < 24 && p[i + 3] > 200) ++n;
    }
    return n;
  }

  // A task later (a timer, not an animation frame: headless Chromium's virtual time runs
  // timers, and a hidden or headless page may not get frames).
  function nextTask() {
    return new Promise((resolve) => setTimeout(resolve, 0));
  }

  // The values of column `id` in the table's row order (missing ones as null).
  function columnValues(report, id) {
    const index = report.table.columns.findIndex((c) => c.id === id);
    return [...report.table.tbody.rows].map((tr) => {
      const v = tr.cells[index].dataset.value;
      return v === undefined ? null : Number(v);
    });
  }

  function inOrder(values, direction) {
    const present = values.filter((v) => v !== null);
    const missingLast = values.slice(present.length).every((v) => v === null);
    return missingLast && present.every((v, i) => i === 0 || direction * (v - present[i - 1]) >= 0);
  }

  async function checkTable(report) {
    const {table, columns} = report.table;
    const counted = (c) => columnValues(report, c.id).filter((v) => v !== null).length;
    // A headline metric when one has two values to order, else the wall time.
    const column = columns.find((c) => c.group === 'metric' && c.numeric && counted(c) >= 2) ||
      columns.find((c) => c.id === 'wall_seconds' && c.numeric) ||
      columns.find((c) => c.numeric && !c.status);
    const result = {column: column ? column.label : null, rows: report.table.tbody.rows.length,
      ascending: false, descending: false, failed: []};
    if (column) {
      const th = table.querySelector(`th[data-col="${CSS.escape(column.id)}"]`);
      th.click();
      await nextTask();
      const up = columnValues(report, column.id);
      result.ascending = inOrder(up, 1) && th.getAttribute('aria-sort') === 'ascending';
      th.click();
      await nextTask();
      const down = columnValues(report, column.id);
      result.descending = inOrder(down, -1) && th.getAttribute('aria-sort') === 'descending';
      result.values = {ascending: up, descending: down};
    } else {
      // Nothing numeric to order: only an empty table is in order by every column.
      result.ascending = result.descending = result.rows === 0;
    }
    for (const tr of report.table.tbody.querySelectorAll('tr.failed')) {
      const error = tr.querySelector('.error');
      result.failed.push({point: tr.cells[0].textContent, error: error ? error.textContent : ''});
    }
    return result;
  }

  async function selftest(report) {
    await nextTask();
    const verdict = {ok: false, errors: strataErrors};
    verdict.charts = report.charts.map(({canvas, title, chart}) => {
      const points = chart.data.datasets.reduce(
        (n, d) => n + d.data.filter((v) => typeof v === 'number').length, 0);
      const ink = inkOf(pixels(canvas));
      return {title, ink, points, drawn: ink > 0 && points > 0};
    });
    verdict.expected_charts = report.pendingCharts.length;
    verdict.pictures = {count: report.images.length,
      loaded: report.images.filter((img) => img.complete && img.naturalWidth > 0).length};
    verdict.overlays = report.overlays.map(({overlay, canvas}) => {
      const drawn = canvas.dataset.drawn === '1';
      const p = pixels(canvas);
      const trajectoryPixels = drawn ? overlay.trajectories.map((t, i) =>
        colourPixels(p, kTrajectoryColours[i % kTrajectoryColours.length])) : [];
      return {map: overlay.map, drawn, ink: inkOf(p), trajectory_pixels: trajectoryPixels};
    });
    verdict.table = await checkTable(report);
    verdict.ok = strataErrors.length === 0 &&
      verdict.charts.length === verdict.expected_charts && verdict.charts.every((c) => c.drawn) &&
      verdict.table.ascending && verdict.table.descending &&
      verdict.pictures.loaded === verdict.pictures.count &&
      verdict.overlays.every((o) => o.drawn && o.ink > 0 && o.trajectory_pixels.every((n) => n > 0));
    const pre = document.getElementById('selftest');
    pre.textContent = JSON.stringify(verdict);
    pre.hidden = false;
    document.title = `${verdict.ok ? 'PASS' : 'FAIL'} ${document.title}`;
  }

  // --- Page -------------------------------------------------------------------------------

  async function main() {
    const data = JSON.parse(document.getElementById('report-data').textContent);
    const report = {pendingCharts: [], charts: [], loads: [], images: [], overlays: [],
      table: null};
    const root = document.getElementById('report');
    root.append(renderHeader(data));
    const notes = renderNotes(data);
    if (notes) root.append(notes);
    root.append(renderTable(data, report), renderCharts(data, report),
      renderPictures(data, report), renderOverlays(data, report));
    root.append(el('footer', {text: 'Written by strata report: one offline file; the charts ' +
      'are drawn with Chart.js, inlined.'}));
    drawCharts(report);
    await Promise.all(report.loads);
    if (window.location.hash === '#selftest') await selftest(report);
  }

  return {main};
})();

document.addEventListener('DOMContentLoaded', () => {
  StrataReport.main().catch((e) => {
    console.error(`strata report: ${e && e.stack ? e.stack : e}`);
    // A page that could not draw itself still answers the self-test, with a failing verdict.
    const pre = document.getElementById('selftest');
    if (window.location.hash === '#selftest' && !pre.textContent) {
      pre.textContent = JSON.stringify({ok: false, errors: strataErrors});
      pre.hidden = false;
    }
  });
});
