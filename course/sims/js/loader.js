// The course's simulation loader, a classic script (so it runs from file://
// as well as from a web server; browsers refuse module scripts on file://).
//
// It finds every element <div data-sim="NAME" data-params='{...}'> that a
// chapter cell emitted, loads _static/sims/NAME.js (the simulation's ES
// module, inlined into a classic script by course.sims.web at build time)
// from next to this file, and calls the module's default export
// render({model, el}) with a small stand-in for anywidget's model.
(function () {
  "use strict";
  var script = document.currentScript;
  var base = script ? script.src.replace(/[?#].*$/, "").replace(/[^/]*$/, "") : "";
  var reg = window.CourseSims || (window.CourseSims = {});
  reg.modules = reg.modules || {};
  var pending = {};

  // anywidget's model API (get, set, on, off, save_changes) over a plain object.
  function localModel(initial) {
    var state = Object.assign({}, initial);
    var handlers = {};
    return {
      get: function (key) { return state[key]; },
      set: function (key, value) {
        if (state[key] === value) return;
        state[key] = value;
        (handlers["change:" + key] || []).slice().forEach(function (f) { f(); });
      },
      on: function (event, f) { (handlers[event] = handlers[event] || []).push(f); },
      off: function (event, f) {
        if (!event) { handlers = {}; return; }
        handlers[event] = (handlers[event] || []).filter(function (g) { return f && g !== f; });
      },
      save_changes: function () {},
    };
  }

  function load(name) {
    if (reg.modules[name]) return Promise.resolve(reg.modules[name]);
    if (!/^[a-z][a-z0-9-]*$/.test(name)) return Promise.reject(new Error("bad simulation name " + name));
    if (!pending[name]) {
      pending[name] = new Promise(function (resolve, reject) {
        var tag = document.createElement("script");
        tag.src = base + name + ".js";
        tag.onload = function () {
          if (reg.modules[name]) resolve(reg.modules[name]);
          else reject(new Error("simulation " + name + " did not register"));
        };
        tag.onerror = function () { reject(new Error("could not load " + tag.src)); };
        document.head.appendChild(tag);
      });
    }
    return pending[name];
  }

  function mount(el) {
    var name = el.getAttribute("data-sim");
    el.setAttribute("data-sim-state", "loading");
    return load(name).then(function (mod) {
      var params = JSON.parse(el.getAttribute("data-params") || "{}");
      var model = localModel(Object.assign({}, mod.defaults, params));
      mod.default.render({ model: model, el: el });
      el.setAttribute("data-sim-state", "ready");
    }).catch(function (err) {
      el.setAttribute("data-sim-state", "error");
      console.error("course simulation " + name + ": " + err);
    });
  }

  function mountAll(root) {
    var els = (root || document).querySelectorAll("[data-sim]:not([data-sim-state])");
    return Promise.all(Array.prototype.map.call(els, mount));
  }

  reg.localModel = localModel;
  reg.load = load;
  reg.mountAll = mountAll;
  if (document.readyState === "loading") {
    document.addEventListener("DOMContentLoaded", function () { mountAll(); });
  } else {
    mountAll();
  }
})();
