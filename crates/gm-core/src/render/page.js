// Animates a plan: each step's picture is pre-drawn (data.frames); this script
// swaps them and fills the panel. The URL may carry #step=N (or ?step=N) and #play.
"use strict";
(function () {
  const data = JSON.parse(document.getElementById("plan-data").textContent);
  const plan = data.plan;
  const frames = data.frames;
  const last = frames.length - 1;
  const $ = (id) => document.getElementById(id);
  const layer = $("step");
  const slider = $("slider");
  const playButton = $("play");
  const trail = Array.from(document.querySelectorAll("#trail .trail"));
  let current = 0;
  let timer = null;

  const fmt = (v, digits) => (v === null || v === undefined ? "-" : Number(v).toFixed(digits));
  const cell = (row, text, cls) => {
    const td = document.createElement("td");
    td.textContent = text;
    if (cls) td.className = cls;
    row.appendChild(td);
  };

  function show(i) {
    if (last < 0) return;
    current = Math.max(0, Math.min(last, Math.round(i) || 0));
    layer.innerHTML = frames[current];
    for (const t of trail) t.style.display = Number(t.dataset.step) <= current ? "" : "none";
    slider.value = String(current);
    const step = plan.steps[current];
    $("step-index").textContent = current + " / " + last;
    const kind = $("step-kind");
    const moves = step.kind === "regrasp" || step.kind === "finger_slide" || step.kind === "finger_roll";
    kind.textContent = step.kind + (moves ? " (finger " + step.finger_moved + ")" : "");
    // A rolling disk turns: its radius line turns from the old orientation to the new.
    for (const spoke of layer.querySelectorAll(".roll-spoke")) {
      const turn = Number(spoke.dataset.turn);
      spoke.style.transformBox = "view-box";
      spoke.style.transformOrigin = spoke.dataset.cx + "px " + spoke.dataset.cy + "px";
      if (typeof spoke.animate === "function") {
        spoke.animate(
          [{ transform: "rotate(" + -turn + "deg)" }, { transform: "rotate(0deg)" }],
          { duration: 800, easing: "ease-in-out" }
        );
      }
    }
    kind.className = "kind-" + step.kind;
    $("step-state").textContent = step.state;
    // A displacement shows its forces while the object moves; other steps
    // their static forces. The heading says which.
    const moving = step.motion || null;
    $("forces-title").textContent = moving ? "Contact forces during motion" : "Contact forces (static)";
    $("step-d").textContent = moving
      ? fmt(moving.d, 4) + " moving (" + fmt(step.d, 4) + " static)"
      : fmt(step.d, 4);
    $("step-cost").textContent = fmt(step.cost, 4);
    // Planned over a box: whether the step holds over it, its worst d and where.
    const robust = $("step-robust");
    if (robust) {
      const r = step.robust;
      if (!r) {
        robust.textContent = "-";
      } else {
        const at = [];
        if (r.at.mu_environment !== null && r.at.mu_environment !== undefined) at.push("\u03bc_env " + fmt(r.at.mu_environment, 3));
        if (r.at.mu_fingers !== null && r.at.mu_fingers !== undefined) at.push("\u03bc_f " + fmt(r.at.mu_fingers, 3));
        at.push("W " + fmt(r.at.weight, 3));
        at.push("c (" + fmt(r.at.center_of_mass[0], 3) + ", " + fmt(r.at.center_of_mass[1], 3) + ")");
        robust.textContent =
          (r.holds ? "holds" : "FAILS") + ", worst d " + (r.d_worst === null ? "no equilibrium" : fmt(r.d_worst, 4)) +
          (r.bound === "exact" ? "" : " (" + r.bound + ")") + " at " + at.join(", ");
        robust.className = r.holds ? "" : "fails";
      }
    }
    $("step-pose").textContent =
      "x " + fmt(step.pose[0], 3) + ", y " + fmt(step.pose[1], 3) + ", \u03b8 " + fmt(step.pose[2], 1) + "\u00b0";
    const body = document.querySelector("#forces tbody");
    body.replaceChildren();
    for (const c of moving ? moving.contacts : step.contacts) {
      const row = document.createElement("tr");
      const who = c.kind === "finger" ? "finger " + c.finger : c.element;
      cell(row, who, c.kind);
      cell(row, c.mode);
      const f = c.force;
      cell(row, f ? fmt(f[0], 3) : "-");
      cell(row, f ? fmt(f[1], 3) : "-");
      cell(row, f ? fmt(Math.hypot(f[0], f[1]), 3) : "-");
      body.appendChild(row);
    }
    $("back").disabled = $("first").disabled = current === 0;
    $("forward").disabled = $("last").disabled = current === last;
  }

  function pause() {
    if (timer !== null) clearInterval(timer);
    timer = null;
    playButton.textContent = "Play";
  }

  function play() {
    if (last <= 0) return;
    if (current >= last) show(0);
    pause();
    playButton.textContent = "Pause";
    timer = setInterval(() => {
      if (current >= last) pause();
      else show(current + 1);
    }, 1000 / Number($("speed").value));
  }

  if (last < 0) {
    $("step-index").textContent = "none";
    $("message").textContent = "No plan (" + plan.status + "): " + (plan.reason || "");
    for (const id of ["first", "back", "play", "forward", "last", "slider", "speed"]) $(id).disabled = true;
    return;
  }
  slider.max = String(last);
  slider.addEventListener("input", () => { pause(); show(Number(slider.value)); });
  playButton.addEventListener("click", () => (timer === null ? play() : pause()));
  $("first").addEventListener("click", () => { pause(); show(0); });
  $("back").addEventListener("click", () => { pause(); show(current - 1); });
  $("forward").addEventListener("click", () => { pause(); show(current + 1); });
  $("last").addEventListener("click", () => { pause(); show(last); });
  $("speed").addEventListener("change", () => { if (timer !== null) play(); });
  document.addEventListener("keydown", (e) => {
    if (e.target instanceof HTMLSelectElement) return;
    const keys = { ArrowLeft: current - 1, ArrowRight: current + 1, Home: 0, End: last };
    if (e.key in keys) { pause(); show(keys[e.key]); e.preventDefault(); }
    else if (e.key === " ") { timer === null ? play() : pause(); e.preventDefault(); }
  });

  const params = new URLSearchParams(location.hash.slice(1) || location.search.slice(1));
  const query = new URLSearchParams(location.search.slice(1));
  show(Number(params.get("step") || query.get("step") || 0));
  if (params.has("play") || query.has("play")) play();
})();
