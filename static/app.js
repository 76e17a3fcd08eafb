// Landing page: GUI and engine status from /api/health, recent jobs from /api/jobs.
"use strict";

function text(value) {
  const span = document.createElement("span");
  span.textContent = value == null ? "" : String(value);
  return span.innerHTML;
}

function describeResult(job) {
  const s = job.summary || {};
  if (job.error) return text(job.error);
  if (job.kind === "plan" && s.status) {
    const length = s.status === "success" ? `, length ${Number(s.path_length).toFixed(1)}` : "";
    return `${text(s.status)}${length}, ${text(s.collision_checks)} checks`;
  }
  if (job.state === "running" && job.progress && job.progress.fraction != null) {
    return `${Math.round(100 * job.progress.fraction)} %`;
  }
  return Object.keys(s).length ? text(JSON.stringify(s).slice(0, 80)) : "";
}

let healthTimer = null;

async function refreshHealth() {
  let preparing = false;
  try {
    const health = await (await fetch("/api/health")).json();
    const gui = health.gui;
    const link = document.getElementById("gui-link");
    link.href = "/gui/";   // the workbench behind this server's own door (its token, its origin)
    document.getElementById("gui-status").innerHTML = !gui.running
      ? `<span class="off">not started</span> (port ${gui.port})`
      : gui.ready ? "running at /gui/" : text(gui.message);
    const e = health.engine;
    const p = e.preparation;
    preparing = p != null && p.state === "preparing";
    const prepared = p == null ? "" : p.state === "ready" ? "" : `${text(p.description)}. `;
    document.getElementById("preparation").innerHTML = prepared
      ? `<strong>${prepared}</strong>${p.first_run ? "This happens once on a new machine; jobs submitted now wait for it." : ""}`
      : "";
    document.getElementById("engine-status").textContent =
      `${e.workers_ready}/${e.workers} workers ready, ${e.jobs_running} running, ${e.jobs_queued} queued; kinds: ${e.kinds.join(", ")}`;
  } catch (error) {
    document.getElementById("engine-status").textContent = `unreachable: ${error}`;
  }
  clearTimeout(healthTimer);
  healthTimer = setTimeout(refreshHealth, preparing ? 1000 : 5000);   // follow a preparation closely
}

async function refreshJobs() {
  const body = document.getElementById("jobs");
  try {
    const jobs = (await (await fetch("/api/jobs?limit=20")).json()).data;
    body.innerHTML = jobs.length ? "" : '<tr><td colspan="6">no jobs yet</td></tr>';
    for (const job of jobs) {
      const row = document.createElement("tr");
      const time = job.duration_s != null ? `${job.duration_s.toFixed(2)} s` : "";
      row.innerHTML = `<td>${text((job.created_at || "").replace("T", " ").slice(0, 19))}</td>` +
        `<td><a href="/api/jobs/${text(job.id)}">${text(job.kind)}</a></td><td>${text(job.scene || "(inline)")}</td>` +
        `<td class="state-${text(job.state)}">${text(job.state)}</td>` +
        `<td>${describeResult(job)}</td><td>${time}</td>`;
      body.appendChild(row);
    }
  } catch (error) {
    body.innerHTML = `<tr><td colspan="6">cannot load jobs: ${text(error)}</td></tr>`;
  }
}

refreshHealth();
refreshJobs();
setInterval(refreshJobs, 2000);
