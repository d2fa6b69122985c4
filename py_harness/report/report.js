// The report's comparisons, in place: every block marked data-compare (a reference, methods and
// their error maps, side by side without JavaScript) gets one view above it that flips between a
// method and the reference, or wipes from one to the other, and shows a method's error map.
// Mouse: click the image to flip (in wipe mode, to move the line), move over it to wipe.
// Keys, with the view focused: F or space flip, W wipe on/off, ← → move the wipe line (or pick
// the previous / next method when not wiping), E the error map, N / P the next / previous method.
"use strict";
(function () {
  function make(tag, cls, text) {
    var e = document.createElement(tag);
    if (cls) e.className = cls;
    if (text) e.textContent = text;
    return e;
  }

  function figureOf(f) {
    var img = f.querySelector("img");
    var cap = f.querySelector("figcaption");
    return { src: img.getAttribute("src"), alt: img.alt, caption: cap ? cap.textContent : img.alt,
             pixelated: img.classList.contains("pixelated"), labels: f.querySelectorAll(".panel-label") };
  }

  function setup(block, index) {
    var refFig = block.querySelector("figure[data-role=reference]");
    if (!refFig) return;
    var ref = figureOf(refFig);
    var methods = [];
    block.querySelectorAll("figure[data-role=method]").forEach(function (f) {
      var e = block.querySelector("figure[data-role=error][data-key='" + f.dataset.key + "']");
      methods.push({ fig: figureOf(f), err: e ? figureOf(e) : null });
    });
    if (!methods.length) return;
    var state = { cur: 0, showing: "method", mode: "flip", pos: 50, err: false };

    var view = make("div", "viewer");
    view.tabIndex = 0;
    view.id = "compare-" + index;
    view.setAttribute("role", "group");
    view.setAttribute("aria-label", "compare a method with the reference: F flip, W wipe, E error map, N/P method");
    var stage = make("div", "stage");
    var under = make("img", "under");
    var over = make("img", "over");
    var line = make("div", "wipe-line");
    var tag = make("span", "tag");
    [under, over].forEach(function (i) { if (ref.pixelated) i.classList.add("pixelated"); });
    stage.append(under, over, line, tag);
    ref.labels.forEach(function (l) { stage.append(l.cloneNode(true)); });
    var bar = make("div", "bar");
    var picks = methods.map(function (m, k) {
      var b = make("button", "pick", m.fig.alt.split(":")[0]);
      b.type = "button";
      b.addEventListener("click", function () { state.cur = k; state.showing = "method"; draw(); });
      bar.append(b);
      return b;
    });
    function button(text, fn) {
      var b = make("button", "act", text);
      b.type = "button";
      b.addEventListener("click", function () { fn(); draw(); view.focus(); });
      bar.append(b);
      return b;
    }
    var flipB = button("flip (F)", flip);
    var wipeB = button("wipe (W)", function () { state.mode = state.mode === "wipe" ? "flip" : "wipe"; });
    var errB = button("error map (E)", function () { state.err = !state.err; });
    var help = make("p", "note keys", "Click the image or press F to flip between the method and the reference; W wipes " +
                    "(move the mouse or press ← →), E shows the error map, N / P the next / previous method.");
    view.append(stage, bar, help);
    block.parentNode.insertBefore(view, block);

    function flip() { state.showing = state.showing === "method" ? "reference" : "method"; }
    function draw() {
      var m = methods[state.cur];
      var shown = state.err && m.err ? m.err : m.fig;
      under.src = ref.src;
      under.alt = ref.alt;
      over.src = shown.src;
      over.alt = shown.alt;
      var wipe = state.mode === "wipe";
      over.style.visibility = wipe || state.showing === "method" ? "visible" : "hidden";
      over.style.clipPath = wipe ? "inset(0 " + (100 - state.pos) + "% 0 0)" : "none";
      line.style.display = wipe ? "block" : "none";
      line.style.left = state.pos + "%";
      tag.textContent = wipe ? shown.alt.split(":")[0] + " | " + ref.alt.split(":")[0]
        : (state.showing === "method" ? shown.caption : ref.caption);
      view.dataset.showing = wipe ? "wipe" : state.showing;
      view.dataset.mode = state.mode;
      view.dataset.wipe = String(state.pos);
      view.dataset.method = String(state.cur);
      view.dataset.error = String(state.err && !!m.err);
      picks.forEach(function (b, k) { b.setAttribute("aria-pressed", String(k === state.cur)); });
      wipeB.setAttribute("aria-pressed", String(wipe));
      errB.setAttribute("aria-pressed", String(state.err));
      errB.disabled = !m.err;
      flipB.disabled = wipe;
    }
    function at(ev) {
      var r = stage.getBoundingClientRect();
      return Math.max(0, Math.min(100, 100 * (ev.clientX - r.left) / Math.max(1, r.width)));
    }
    stage.addEventListener("click", function (ev) {
      if (state.mode === "wipe") state.pos = at(ev); else flip();
      draw();
      view.focus();
    });
    stage.addEventListener("mousemove", function (ev) {
      if (state.mode === "wipe") { state.pos = at(ev); draw(); }
    });
    view.addEventListener("keydown", function (ev) {
      if (ev.target !== view || ev.altKey || ev.ctrlKey || ev.metaKey) return;
      var k = ev.key.toLowerCase(), n = methods.length;
      if (k === "f" || k === " ") { if (state.mode === "wipe") state.mode = "flip"; flip(); }
      else if (k === "w") state.mode = state.mode === "wipe" ? "flip" : "wipe";
      else if (k === "e") state.err = !state.err;
      else if (k === "n") state.cur = (state.cur + 1) % n;
      else if (k === "p") state.cur = (state.cur + n - 1) % n;
      else if (k === "arrowright" || k === "arrowleft") {
        var d = k === "arrowright" ? 1 : -1;
        if (state.mode === "wipe") state.pos = Math.max(0, Math.min(100, state.pos + 5 * d));
        else state.cur = (state.cur + n + d) % n;
      } else return;
      ev.preventDefault();
      draw();
    });
    draw();
  }

  document.documentElement.classList.add("js");
  document.querySelectorAll("[data-compare]").forEach(setup);
})();
