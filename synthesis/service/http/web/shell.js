// Loader of the gyrosyn results page (docs/service.md#results-page). Public, like index.html:
// it holds no data. It keeps the bearer token in sessionStorage (this tab only), fetches the
// application (/ui/app.js, /ui/app.css) with it and starts it; on 401 it asks for the token.
(function () {
  'use strict';
  const KEY = 'gyrosyn.token';

  function token() {
    return sessionStorage.getItem(KEY) || '';
  }
  function authHeaders() {
    const t = token();
    return t ? { Authorization: 'Bearer ' + t } : {};
  }
  function forget() {
    sessionStorage.removeItem(KEY);
  }

  function showLogin(message) {
    const form = document.getElementById('login');
    const app = document.getElementById('app');
    app.replaceChildren();
    form.hidden = false;
    document.getElementById('login-error').textContent = message || '';
    document.getElementById('token-input').focus();
  }

  async function boot() {
    let js;
    try {
      js = await fetch('/ui/app.js', { headers: authHeaders(), cache: 'no-store' });
    } catch (e) {
      document.getElementById('app').textContent = 'Cannot reach the server: ' + e;
      return;
    }
    if (js.status === 401) {
      const had = token() !== '';
      forget();
      showLogin(had ? 'The server refused this token.' : '');
      return;
    }
    if (!js.ok) {
      document.getElementById('app').textContent = 'Cannot load the page: HTTP ' + js.status;
      return;
    }
    document.getElementById('login').hidden = true;
    document.getElementById('forget-token').hidden = token() === '';
    const css = await fetch('/ui/app.css', { headers: authHeaders(), cache: 'no-store' });
    if (css.ok) {
      const link = document.createElement('link');
      link.rel = 'stylesheet';
      link.href = URL.createObjectURL(new Blob([await css.text()], { type: 'text/css' }));
      document.head.appendChild(link);
    }
    window.gyrosynShell = { token, authHeaders, forget, showLogin };
    const script = document.createElement('script');
    script.src = URL.createObjectURL(new Blob([await js.text()], { type: 'text/javascript' }));
    document.head.appendChild(script);
  }

  document.getElementById('login').addEventListener('submit', function (event) {
    event.preventDefault();
    const value = document.getElementById('token-input').value.trim();
    if (value === '') return;
    sessionStorage.setItem(KEY, value);
    document.getElementById('token-input').value = '';
    boot();
  });
  document.getElementById('forget-token').addEventListener('click', function () {
    forget();
    location.reload();
  });
  boot();
})();
