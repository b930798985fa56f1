// The side panel: layer toggles, the task answers, eval legend and the selected node's details.
function esc(text) {
  return String(text ?? '').replace(/[&<>"']/g, (c) => `&#${c.charCodeAt(0)};`);
}

function swatch(rgb) {
  return `<span class="swatch" style="background:rgb(${rgb.join(',')})"></span>`;
}

function nodeLink(meta, id) {
  const node = meta.nodes.find((n) => n.id === id);
  return node ? `<a href="#" class="node-link" data-id="${esc(id)}">${esc(id)} ${esc(node.label)}</a>`
              : esc(id);
}

export function nodeHtml(node, meta) {
  const rows = [
    ['id', esc(node.id)], ['kind', esc(node.kind)], ['label', esc(node.label)],
    ['affordance', esc(node.affordance ?? '-')],
    ['detections', esc(node.num_detections)], ['confidence', esc(node.confidence.toFixed(3))],
    ['points', `${node.num_points} shown of ${node.num_points_total}`],
    ['parent', node.parent ? nodeLink(meta, node.parent) : '-'],
    ['children', node.children.length ? node.children.map((c) => nodeLink(meta, c)).join('<br>') : '-'],
  ];
  if (meta.eval && node.kind === 'element') {
    rows.push(['eval', esc(meta.eval.status[node.id] || 'fp')]);
  }
  const relations = meta.edges.filter((e) => e.relation !== 'has_part' &&
                                             (e.source === node.id || e.target === node.id))
      .map((e) => `${nodeLink(meta, e.source)} ${esc(e.relation)} ${nodeLink(meta, e.target)}`);
  if (relations.length) rows.push(['relations', relations.join('<br>')]);
  return `<h3>${swatch(node.color)}${esc(node.id)} ${esc(node.label)}</h3><table>` +
         rows.map(([k, v]) => `<tr><th>${k}</th><td>${v}</td></tr>`).join('') + '</table>';
}

export function missedHtml(meta) {
  if (!meta.eval || !meta.eval.missed.length) return '';
  return '<b>missed</b><br>' +
         meta.eval.missed.map((m) => `${esc(m.annot_id)} ${esc(m.name)}`).join('<br>');
}

function toggle(name, label, checked) {
  return `<label><input type="checkbox" id="toggle-${name}" data-layer="${name}"` +
         `${checked ? ' checked' : ''}> ${label}</label>`;
}

export function buildPanel(meta, on) {
  const panel = document.getElementById('panel');
  const counts = `${meta.nodes.filter((n) => n.kind === 'object').length} objects, ` +
                 `${meta.nodes.filter((n) => n.kind === 'element').length} elements`;
  let html = `<h2>scene ${esc(meta.scene_id)}</h2><div class="small">${counts}</div><div class="layers">`;
  html += toggle('boxes', 'boxes', true) + toggle('has_part', 'has-part edges', true);
  html += toggle('spatial', 'spatial edges', true);
  if (meta.scan) html += toggle('scan', `laser scan (${meta.scan.count} of ${meta.scan.total})`, true);
  if (meta.trajectories.length) html += toggle('trajectory', 'camera trajectory', true);
  html += '</div>';
  if (meta.eval) {
    const s = meta.eval.summary;
    html += `<div class="eval"><label><input type="checkbox" id="toggle-eval"> evaluation</label> ` +
            `<span class="small">(${esc(meta.eval.source)})</span><br>` +
            `${swatch([40, 200, 70])}true positive ${s.tp} ${swatch([230, 40, 40])}false positive ${s.fp} ` +
            `${swatch([40, 120, 255])}missed ${s.missed}<div id="missed-list" class="small"></div></div>`;
  } else {
    html += '<div id="missed-list"></div>';
  }
  // The selected node first: the task list can be long.
  html += '<div id="node-info" class="node-info"></div>';
  if (meta.answers) {
    html += `<h3>tasks (${esc(meta.answers.grounder)})</h3><ol class="answers" start="0">` +
            meta.answers.answers.map((a, i) =>
                `<li class="answer" data-idx="${i}">${esc(a.description)} ` +
                `<span class="small">${esc(a.node_ids.join(' ') || 'no answer')}</span></li>`).join('') +
            '</ol>';
  }
  panel.innerHTML = html;
  panel.addEventListener('click', (ev) => {
    const answer = ev.target.closest('.answer');
    if (answer) on.onAnswer(Number(answer.dataset.idx));
    const link = ev.target.closest('.node-link');
    if (link) { ev.preventDefault(); on.onNode(link.dataset.id); }
  });
  panel.addEventListener('change', (ev) => {
    if (ev.target.id === 'toggle-eval') on.onEval(ev.target.checked);
    else if (ev.target.dataset.layer) on.onLayer(ev.target.dataset.layer, ev.target.checked);
  });
}
