// report.html's 3D view (a classic script, inlined after three.js and its OrbitControls).
// Reads #mesh-data (written by src/report/write_report_html.cpp), draws the mesh coloured by
// chart or by per-face area distortion with the cut lines, and sets <body data-status>:
// "ready" once a frame with the mesh in it has been drawn, "error: <why>" otherwise.
(function () {
  'use strict';
  var body = document.body;
  var message = document.getElementById('viewer-message');

  function fail(why) {
    body.setAttribute('data-status', 'error: ' + why);
    if (message) {
      message.textContent = '3D view unavailable: ' + why + '. The summary and the pattern below do not need it.';
      message.className = 'cf-viewer-message cf-viewer-error';
    }
  }

  function decode(b64, Type) {
    var bin = atob(b64);
    var bytes = new Uint8Array(bin.length);
    for (var i = 0; i < bin.length; i += 1) bytes[i] = bin.charCodeAt(i);
    return new Type(bytes.buffer);
  }

  function hexToRgb(hex) {
    var v = parseInt(hex.slice(1), 16);
    return [((v >> 16) & 255) / 255, ((v >> 8) & 255) / 255, (v & 255) / 255];
  }

  // Diverging map for ln(area ratio): blue (shrunk on the plane) - white - red (stretched), +-1.
  function distortionColour(x) {
    var t = Math.max(-1, Math.min(1, x));
    if (t < 0) return [1 + 0.85 * t, 1 + 0.6 * t, 1];
    return [1, 1 - 0.75 * t, 1 - 0.85 * t];
  }

  function main() {
    var dataNode = document.getElementById('mesh-data');
    if (!dataNode) throw new Error('no mesh data in the page');
    var data = JSON.parse(dataNode.textContent);
    if (typeof THREE === 'undefined')
      throw new Error('three.js is not in this page (cutflow was built without it)');
    if (typeof THREE.OrbitControls === 'undefined') throw new Error('three.js OrbitControls is missing');

    var q = decode(data.positions_u16, Uint16Array);
    var faces = decode(data.faces_u32, Uint32Array);
    var cutEdges = decode(data.cut_edges_u32, Uint32Array);
    var logArea = decode(data.log_area_i8_per_50, Int8Array);
    var lo = data.bbox_min, hi = data.bbox_max;
    var centre = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])];
    var radius = 0.5 * Math.sqrt(Math.pow(hi[0] - lo[0], 2) + Math.pow(hi[1] - lo[1], 2) + Math.pow(hi[2] - lo[2], 2));
    if (!(radius > 0)) throw new Error('the mesh has no extent');
    var nv = q.length / 3, nf = faces.length / 3;
    var p = new Float32Array(3 * nv);
    for (var v = 0; v < nv; v += 1)
      for (var k = 0; k < 3; k += 1) p[3 * v + k] = lo[k] + (q[3 * v + k] / 65535) * (hi[k] - lo[k]) - centre[k];

    // Smooth normals per chart from the indexed mesh, then one vertex per face corner so that a
    // face can have its own colour.
    var indexed = new THREE.BufferGeometry();
    indexed.setAttribute('position', new THREE.BufferAttribute(p, 3));
    indexed.setIndex(new THREE.BufferAttribute(faces, 1));
    indexed.computeVertexNormals();
    var geometry = indexed.toNonIndexed();
    var colours = new Float32Array(9 * nf);
    geometry.setAttribute('color', new THREE.BufferAttribute(colours, 3));

    var faceChart = new Int32Array(nf);
    var chartRgb = data.charts.map(function (c) { return hexToRgb(c.color); });
    data.charts.forEach(function (c, i) { for (var f = c.f0; f < c.f0 + c.nf; f += 1) faceChart[f] = i; });

    var mode = 'chart', highlighted = -1;
    function paint() {
      for (var f = 0; f < nf; f += 1) {
        var rgb;
        if (mode === 'distortion') rgb = distortionColour(logArea[f] / 50);
        else rgb = chartRgb[faceChart[f]];
        if (highlighted >= 0 && faceChart[f] !== highlighted)
          rgb = [0.55 + 0.3 * rgb[0], 0.55 + 0.3 * rgb[1], 0.55 + 0.3 * rgb[2]];
        for (var c = 0; c < 3; c += 1)
          for (var k = 0; k < 3; k += 1) colours[9 * f + 3 * c + k] = rgb[k];
      }
      geometry.attributes.color.needsUpdate = true;
    }
    paint();

    var canvas = document.getElementById('view3d');
    var renderer;
    try {
      renderer = new THREE.WebGLRenderer({ canvas: canvas, antialias: true, preserveDrawingBuffer: true });
    } catch (e) {
      throw new Error('WebGL is not available here (' + (e && e.message ? e.message : e) + ')');
    }
    renderer.setPixelRatio(window.devicePixelRatio || 1);
    var scene = new THREE.Scene();
    scene.background = new THREE.Color(0xffffff);
    var material = new THREE.MeshLambertMaterial({
      vertexColors: true, side: THREE.DoubleSide,
      polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1
    });
    var mesh = new THREE.Mesh(geometry, material);
    scene.add(mesh);

    var linePos = new Float32Array(3 * cutEdges.length);
    for (var e = 0; e < cutEdges.length; e += 1)
      for (var kk = 0; kk < 3; kk += 1) linePos[3 * e + kk] = p[3 * cutEdges[e] + kk];
    var lineGeometry = new THREE.BufferGeometry();
    lineGeometry.setAttribute('position', new THREE.BufferAttribute(linePos, 3));
    scene.add(new THREE.LineSegments(lineGeometry, new THREE.LineBasicMaterial({ color: 0x8b0000 })));

    var camera = new THREE.PerspectiveCamera(35, 1, radius * 0.01, radius * 100);
    scene.add(camera);
    scene.add(new THREE.AmbientLight(0xffffff, 0.45));
    var light = new THREE.DirectionalLight(0xffffff, 0.7);
    light.position.set(-0.3, 0.5, 1);
    camera.add(light);
    var controls = new THREE.OrbitControls(camera, renderer.domElement);

    // Three-quarter view as in preview.png: turned 35 degrees, tipped 25 degrees.
    function resetView() {
      var d = radius / Math.sin((35 / 2) * Math.PI / 180) * 1.05;
      var yaw = 35 * Math.PI / 180, pitch = 25 * Math.PI / 180;
      camera.position.set(-d * Math.cos(pitch) * Math.sin(yaw), d * Math.sin(pitch), d * Math.cos(pitch) * Math.cos(yaw));
      controls.target.set(0, 0, 0);
      controls.update();
    }
    function render() { renderer.render(scene, camera); }
    function resize() {
      var box = canvas.parentNode.getBoundingClientRect();
      var w = Math.max(64, Math.floor(box.width)), h = Math.max(64, Math.floor(box.height));
      renderer.setSize(w, h, false);
      camera.aspect = w / h;
      camera.updateProjectionMatrix();
      render();
    }
    controls.addEventListener('change', render);
    window.addEventListener('resize', resize);
    resetView();
    resize();

    document.getElementById('reset-view').addEventListener('click', function () { resetView(); render(); });
    var modeButton = document.getElementById('colour-mode');
    var legend = document.getElementById('legend');
    modeButton.addEventListener('click', function () {
      mode = mode === 'chart' ? 'distortion' : 'chart';
      modeButton.textContent = mode === 'chart' ? 'Colour by distortion' : 'Colour by chart';
      legend.innerHTML = mode === 'chart' ? 'colour: chart'
        : 'colour: ln(area on the plane / area in 3D), <span class="cf-blue">-1 shrunk</span> ' +
          '&ndash; 0 &ndash; <span class="cf-red">+1 stretched</span>';
      body.setAttribute('data-colour-mode', mode);
      paint();
      render();
    });
    body.setAttribute('data-colour-mode', mode);

    // Hovering a panel of the inlined pattern highlights its chart.
    data.charts.forEach(function (c, i) {
      var panel = document.getElementById('panel_' + c.id);
      if (!panel) return;
      panel.addEventListener('mouseenter', function () {
        highlighted = i;
        panel.classList.add('cf-hi');
        paint();
        render();
      });
      panel.addEventListener('mouseleave', function () {
        highlighted = -1;
        panel.classList.remove('cf-hi');
        paint();
        render();
      });
    });

    // Did the frame draw the mesh? Sample the drawing buffer for non-background pixels.
    var gl = renderer.getContext();
    if (gl.isContextLost()) throw new Error('the WebGL context was lost');
    var w = gl.drawingBufferWidth, h = gl.drawingBufferHeight, px = new Uint8Array(4), drawn = 0, samples = 0;
    for (var sy = 1; sy < 32; sy += 1)
      for (var sx = 1; sx < 32; sx += 1) {
        gl.readPixels(Math.floor(sx * w / 32), Math.floor(sy * h / 32), 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
        samples += 1;
        if (px[0] < 250 || px[1] < 250 || px[2] < 250) drawn += 1;
      }
    body.setAttribute('data-view-coverage', (drawn / samples).toFixed(3));
    if (drawn === 0) throw new Error('the 3D view drew nothing');
    if (message) message.style.display = 'none';
    body.setAttribute('data-status', 'ready');
  }

  try {
    main();
  } catch (e) {
    fail(e && e.message ? e.message : String(e));
  }
})();
